# The Crazyflie app (firmware/crazyflie): its plain C part against the simulator (compiled by cc
# and loaded), the exported policy on QEMU's STM32F405 (the bare-metal harness in tests/qemu_m4),
# and the app built into the real firmware (firmware_build.sh).
target_link_libraries(test_crazyflie PRIVATE ${CMAKE_DL_LIBS})
target_include_directories(test_crazyflie PRIVATE ${PROJECT_SOURCE_DIR}/firmware/crazyflie/src)
target_compile_definitions(
  test_crazyflie PRIVATE NASRL_APP_SOURCE="${PROJECT_SOURCE_DIR}/firmware/crazyflie/src"
                         NASRL_MAIN_JOB_POLICY="${PROJECT_SOURCE_DIR}/docs/main_job/policy.h"
                         NASRL_QEMU_HARNESS="${PROJECT_SOURCE_DIR}/tests/qemu_m4")
add_test(NAME crazyflie COMMAND test_crazyflie [crazyflie]
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Skipped (77) without the cross compiler or the emulator.
add_test(NAME qemu_m4
         COMMAND sh -c "for tool in arm-none-eabi-gcc qemu-system-arm; do command -v $tool > /dev/null || { echo \"skipped: $tool not found (scripts/bootstrap installs gcc-arm-none-eabi and qemu-system-arm)\"; exit 77; }; done; exec \"$0\" [qemu]"
                 $<TARGET_FILE:test_crazyflie>
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(qemu_m4 PROPERTIES SKIP_RETURN_CODE 77)

# The firmware build takes minutes from scratch: not in the sanitizer runs, which build no C++
# here. Skipped (77) without the firmware snapshot or the cross compiler.
if(NOT NASRL_SKIP_SLOW_TESTS)
  add_test(NAME crazyflie_firmware
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_build.sh
                   --app ${PROJECT_SOURCE_DIR}/firmware/crazyflie
                   --policy ${PROJECT_SOURCE_DIR}/docs/main_job/policy.h
                   --snapshot-dir ${PROJECT_SOURCE_DIR}/../shared/crazyflie-firmware
                   --work ${CMAKE_CURRENT_BINARY_DIR}/firmware)
  set_tests_properties(crazyflie_firmware PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 3600)
endif()
