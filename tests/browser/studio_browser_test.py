#!/usr/bin/python3
"""The studio's page in a real browser: headless Chromium driven by Selenium opens the page,
uploads a picture through the file input, waits for the overlay and the preview, exports a GIF
and checks the download (GIF89a, the frame count asked), saves the settings and replays them
with `charanim animate --config` (the same bytes as the export), and saves a screenshot of the page (overlay, sliders,
preview, the finished export) that must not be blank.

Usage: studio_browser_test.py --charanim BUILD/charanim --picture PICTURE --out FOLDER [--frames N]
Exit 0 passed, 1 failed, 77 skipped (no Chromium, chromedriver or Selenium).
"""

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zlib

SKIP = 77


def gif_frames(data):
    """Number of images in a GIF (its image descriptors), walking the blocks."""
    if data[:6] != b"GIF89a":
        raise ValueError("not a GIF89a file: %r" % data[:6])
    pos = 13
    if data[10] & 0x80:
        pos += 3 * (2 << (data[10] & 7))
    frames = 0
    while pos < len(data):
        block = data[pos]
        if block == 0x3B:
            return frames
        if block == 0x21:
            pos += 2
        elif block == 0x2C:
            frames += 1
            flags = data[pos + 9]
            pos += 10
            if flags & 0x80:
                pos += 3 * (2 << (flags & 7))
            pos += 1  # LZW minimum code size
        else:
            raise ValueError("bad GIF block 0x%02x at %d" % (block, pos))
        while data[pos] != 0:  # sub-blocks
            pos += data[pos] + 1
        pos += 1
    raise ValueError("GIF without a trailer")


def png_distinct_rows(path):
    """How many different scanlines a PNG screenshot has (1 = a blank page)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("screenshot is not a PNG")
    pos, idat, width, channels = 8, b"", 0, 4
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width = int.from_bytes(body[:4], "big")
            channels = {2: 3, 6: 4, 0: 1, 4: 2}.get(body[9], 4)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 1 + width * channels
    # Rows differ after PNG filtering too; good enough to tell a blank page from a drawn one.
    return len({raw[i + 1:i + stride] for i in range(0, len(raw), stride)})


def start_studio(charanim, tmp):
    env = dict(os.environ, TMPDIR=tmp)
    proc = subprocess.Popen([charanim, "studio", "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    if "http://" not in line:
        raise RuntimeError("no URL in the studio's first line: %r %s" % (line, proc.stderr.read()))
    url = line[line.index("http://"):].split()[0]
    return proc, url


def make_driver(downloads):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,1180", "--no-first-run", "--disable-extensions",
                "--user-data-dir=" + os.path.join(downloads, "profile")]:
        options.add_argument(arg)
    options.add_experimental_option("prefs", {"download.default_directory": downloads,
                                              "download.prompt_for_download": False})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    driver.execute_cdp_cmd("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads})
    return driver


def wait_for(driver, name, timeout):
    """Waits until <body data-NAME> is "ready" or "done"; fails on "error"."""
    end = time.time() + timeout
    while time.time() < end:
        value = driver.execute_script("return document.body.dataset[arguments[0]] || ''", name)
        if value in ("ready", "done"):
            return
        if value == "error":
            raise AssertionError("%s failed: %s | %s" % (name,
                                 driver.find_element("id", "preview-state").text,
                                 driver.find_element("id", "export-state").text))
        time.sleep(0.1)
    raise AssertionError("timed out waiting for the %s" % name)


def wait_for_download(folder, name, timeout):
    path = os.path.join(folder, name)
    end = time.time() + timeout
    while time.time() < end:
        if os.path.exists(path) and not os.path.exists(path + ".crdownload") and os.path.getsize(path) > 0:
            return path
        time.sleep(0.1)
    raise AssertionError("no download %s; the folder holds %s" % (name, os.listdir(folder)))


def overlay_pixels(driver):
    """Pixels of the overlay canvas in the matte outline's green: the overlay was drawn."""
    return driver.execute_script("""
        const c = document.getElementById('overlay');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
          if (Math.abs(d[i] - 0x30) < 40 && Math.abs(d[i + 1] - 0xe0) < 40 && Math.abs(d[i + 2] - 0x60) < 40) n++;
        return n;""")


def drag_part_corner(driver, dx, dy):
    """Drags the moving part's resize corner on the overlay by (dx, dy) CSS pixels."""
    from selenium.webdriver.common.action_chains import ActionChains
    canvas = driver.find_element("id", "overlay")
    x, y, width, height = driver.execute_script("""
        const c = document.getElementById('overlay'), r = c.getBoundingClientRect();
        const b = state.partBox, k = r.width / c.width;
        return [(b[0] + b[2]) * k, (b[1] + b[3]) * k, r.width, r.height];""")
    driver.execute_script("document.body.dataset.overlay = ''; document.body.dataset.preview = ''")
    ActionChains(driver).move_to_element_with_offset(canvas, int(x - width / 2), int(y - height / 2)) \
        .click_and_hold().move_by_offset(dx, dy).release().perform()


def run(args, downloads, tmp):
    proc, url = start_studio(args.charanim, tmp)
    driver = None
    try:
        driver = make_driver(downloads)
        driver.get(url)
        assert driver.title == "charanim studio", driver.title
        driver.execute_script("""const f = document.getElementById('frames');
            f.value = arguments[0]; f.dispatchEvent(new Event('input'));""", args.frames)
        driver.find_element("id", "file").send_keys(os.path.abspath(args.picture))
        started = time.time()
        wait_for(driver, "overlay", 120)
        wait_for(driver, "preview", 120)
        print("overlay and preview in %.1f s" % (time.time() - started))
        assert overlay_pixels(driver) > 50, "the overlay has no matte outline"
        assert driver.execute_script("return document.getElementById('preview').naturalWidth") > 0
        # Dragging the part's corner makes it a box (part.mode rect), and the page asks again.
        before = driver.execute_script("return state.partBox.slice()")
        drag_part_corner(driver, -12, -10)
        wait_for(driver, "overlay", 120)
        wait_for(driver, "preview", 120)
        after = driver.execute_script("return state.partBox.slice()")
        mode = driver.execute_script("return document.getElementById('part').value")
        assert mode == "rect" and after != before, "dragging the part: %s %s -> %s" % (mode, before, after)
        print("part box dragged: %s -> %s" % (before, after))
        driver.find_element("id", "format").send_keys("GIF")
        driver.find_element("id", "export").click()
        wait_for(driver, "export", 300)
        stem = os.path.splitext(os.path.basename(args.picture))[0]
        gif = wait_for_download(downloads, stem + ".gif", 30)
        with open(gif, "rb") as f:
            frames = gif_frames(f.read())
        assert frames == args.frames, "the GIF has %d frames, %d were asked" % (frames, args.frames)
        driver.find_element("id", "save").click()
        settings = wait_for_download(downloads, "settings.json", 30)
        replay = os.path.join(downloads, "replay.gif")
        subprocess.run([args.charanim, "animate", args.picture, "--config", settings, "-o", replay, "-q"],
                       check=True, timeout=300)
        with open(replay, "rb") as a, open(gif, "rb") as b:
            assert a.read() == b.read(), "charanim animate --config settings.json differs from the export"
        os.makedirs(args.out, exist_ok=True)
        shot = os.path.join(args.out, "studio.png")
        driver.save_screenshot(shot)
        distinct = png_distinct_rows(shot)
        assert distinct > 20, "the screenshot is blank (%d distinct rows)" % distinct
        print("download %s: GIF89a, %d frames, the same bytes as the CLI with the saved settings; "
              "screenshot %s (%d distinct rows)"
              % (os.path.basename(gif), frames, shot, distinct))
    finally:
        if driver is not None:
            driver.quit()
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=60)
    assert code == 0, "the studio exited with %d: %s" % (code, proc.stderr.read())
    assert not os.listdir(tmp), "the studio left %s" % os.listdir(tmp)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--charanim", required=True)
    parser.add_argument("--picture", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--frames", type=int, default=6)
    args = parser.parse_args()
    try:
        import selenium  # noqa: F401
    except ImportError:
        print("skipped: python3-selenium is not installed")
        return SKIP
    if not shutil.which("chromium") or not shutil.which("chromedriver"):
        print("skipped: chromium or chromedriver (chromium-driver) is not installed")
        return SKIP
    with tempfile.TemporaryDirectory() as downloads, tempfile.TemporaryDirectory() as tmp:
        try:
            run(args, downloads, tmp)
        except AssertionError as e:
            print("FAILED:", e)
            return 1
    print("passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
