# One subdirectory per pipeline stage; each adds its sources to the charanim target.
foreach(stage core io extract contour face correspond regression warp render pipeline)
  add_subdirectory(${stage})
endforeach()
