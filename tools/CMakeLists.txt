# tools: everything around the ECU application: the vehicle simulator and the
# dataset generator, the DBC code generator, feature extraction, training and
# evaluation. Each tool is a subfolder.
foreach(dir dbcgen sim features eval train import tyre_fit)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
