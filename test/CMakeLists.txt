# One folder per module, one test file per feature. Labels:
#   unit         fast, pure tests of one module
#   integration  several modules together (replays, end-to-end)
#   socketcan    real kernel CAN: 'vcan' tests need a kernel with vcan, 'uml' runs them in user-mode-linux
#   slow         more than ~30 s; excluded from the cross (qemu) runs
#   threads      concurrent code; the tsan preset runs exactly these under ThreadSanitizer
foreach(dir platform drivers estimation nn sim tools app socketcan import)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
