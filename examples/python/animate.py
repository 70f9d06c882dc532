"""Animates the character of a picture into a GIF: python3 animate.py PICTURE OUT.gif"""
import sys

import cv2
import charanim

image = cv2.imread(sys.argv[1], cv2.IMREAD_UNCHANGED)  # H×W×3 BGR, or H×W×4 BGRA
config = {"schedule": {"frames": 24, "fps": 12}}       # any keys of --save-config's JSON
report = charanim.animate(image, config, output=sys.argv[2])  # as `charanim animate -o OUT.gif`
print(f"{sys.argv[2]}: {report['frames']} frames, part {report['part']['kind']}")
