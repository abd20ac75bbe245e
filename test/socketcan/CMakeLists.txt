# Real SocketCAN tests against the kernel CAN stack.
#   label vcan: needs vcan0 and vcan1 up and root (CI: inside user-mode-linux);
#   label uml:  boots ONE user-mode-linux VM and runs `ctest -L vcan` of this build dir inside it.
# Host-only: the VM runs host binaries, and canplayer/ip/tc come from the host.
if(NOT CMAKE_CROSSCOMPILING)
  velest_add_test(test_socketcan_vcan LABELS "socketcan;vcan" TIMEOUT 180
    SOURCES vcan_test.cpp
    LIBS velest_drivers)
  set_tests_properties(test_socketcan_vcan PROPERTIES RUN_SERIAL TRUE)

  add_test(NAME socketcan_uml
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/uml-run.sh --timeout 840
            ${CMAKE_CTEST_COMMAND} --test-dir ${PROJECT_BINARY_DIR} -L vcan --output-on-failure --timeout 300)
  set_tests_properties(socketcan_uml PROPERTIES LABELS "socketcan;uml;slow" TIMEOUT 900 RUN_SERIAL TRUE)
endif()
