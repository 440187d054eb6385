# Every directory examples/<name>/ with a main.cpp becomes the program <name>.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

file(GLOB nasrl_example_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS nasrl_example_dirs)
  get_filename_component(name ${dir} NAME)
  if(NOT EXISTS ${dir}/main.cpp)
    continue()
  endif()
  if(name STREQUAL "ppo_mujoco" AND NOT TARGET nasrl::mujoco)
    message(STATUS "nasrl: skipping example ppo_mujoco (MuJoCo 2.x not found)")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE nasrl::nasrl CLI11::CLI11 nlohmann_json::nlohmann_json)
  if(TARGET nasrl::bullet)
    target_link_libraries(${name} PRIVATE nasrl::bullet)
  endif()
  if(name STREQUAL "ppo_mujoco")
    target_link_libraries(${name} PRIVATE nasrl::mujoco)
  endif()
  if(TARGET nasrl::mpi)  # examples/common/communicator.hpp: runs under mpirun unchanged
    target_link_libraries(${name} PRIVATE nasrl::mpi)
    target_compile_definitions(${name} PRIVATE NASRL_EXAMPLES_WITH_MPI=1)
  endif()
  nasrl_strict_warnings(${name})
  nasrl_native(${name})
endforeach()

# The main job's GHN size (the weight decoder's feature width). 32 trains faster than the
# HyperPPO reference's 128 and exported better small policies on the paired seeds (README, "The
# main job"); 128 stays one option away.
set(NASRL_MAIN_JOB_GHN_FEATURES 32 CACHE STRING
    "hyperppo_quadrotor: the GHN weight decoder's feature width (128 = the HyperPPO reference)")
if(NOT NASRL_MAIN_JOB_GHN_FEATURES MATCHES "^[1-9][0-9]*$")
  message(FATAL_ERROR "NASRL_MAIN_JOB_GHN_FEATURES = '${NASRL_MAIN_JOB_GHN_FEATURES}', expected a "
                      "positive whole number (128 = the HyperPPO reference)")
endif()
# And its observation: with ON the policies also see the integral of the position error
# (env::bullet::QuadrotorWithErrorIntegral, 21 inputs instead of 18).
option(NASRL_MAIN_JOB_ERROR_INTEGRAL
       "hyperppo_quadrotor: the policies also observe the integral of the position error" OFF)
# Or the integral shifts the goal the 18-input policies see (env::bullet::QuadrotorWithGoalShift).
option(NASRL_MAIN_JOB_GOAL_SHIFT
       "hyperppo_quadrotor: the integral of the position error shifts the goal the policies see" OFF)
if(NASRL_MAIN_JOB_ERROR_INTEGRAL AND NASRL_MAIN_JOB_GOAL_SHIFT)
  message(FATAL_ERROR "NASRL_MAIN_JOB_ERROR_INTEGRAL and NASRL_MAIN_JOB_GOAL_SHIFT are both ON, "
                      "expected at most one")
endif()
if(TARGET hyperppo_quadrotor)
  target_compile_definitions(hyperppo_quadrotor
                             PRIVATE NASRL_MAIN_JOB_GHN_FEATURES=${NASRL_MAIN_JOB_GHN_FEATURES}
                                     NASRL_MAIN_JOB_ERROR_INTEGRAL=$<BOOL:${NASRL_MAIN_JOB_ERROR_INTEGRAL}>
                                     NASRL_MAIN_JOB_GOAL_SHIFT=$<BOOL:${NASRL_MAIN_JOB_GOAL_SHIFT}>)
endif()

# Every example's --help fits 100 columns and lists its flags under exactly these headings, in
# this order (common/help_format.hpp, common/test_help.sh); readme_tour takes no flags.
if(NASRL_BUILD_TESTS)
  set(nasrl_ppo "PPO (PpoConfig)")
  set(nasrl_help_custom_search_space Run DARTS ${nasrl_ppo})
  set(nasrl_help_darts_pendulum Run Search DARTS Evaluation ${nasrl_ppo})
  set(nasrl_help_darts_quadrotor Run Quadrotor Search DARTS Evaluation ${nasrl_ppo})
  set(nasrl_help_darts_walker Run Walker Search DARTS Evaluation ${nasrl_ppo})
  set(nasrl_help_env_rollout Run Quadrotor)
  set(nasrl_help_export_policy Positionals Run Evaluation Robustness Export)
  set(nasrl_help_hyperppo_quadrotor Run Quadrotor Search Evaluation Robustness Export ${nasrl_ppo})
  set(nasrl_help_hyperppo_walker Run Walker Search ${nasrl_ppo})
  set(nasrl_help_ppo_quadrotor Run Quadrotor Evaluation Robustness ${nasrl_ppo})
  set(nasrl_help_ppo_walker Run Walker Evaluation ${nasrl_ppo})
  set(nasrl_help_sparse_walker Run "Sparse policies" Evaluation ${nasrl_ppo})
  foreach(name custom_search_space darts_pendulum darts_quadrotor darts_walker env_rollout
               export_policy hyperppo_quadrotor hyperppo_walker ppo_quadrotor ppo_walker
               sparse_walker)
    add_test(NAME ${name}_help
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/common/test_help.sh $<TARGET_FILE:${name}>
                     ${nasrl_help_${name}})
  endforeach()
endif()

# ppo_mujoco (with MuJoCo): its --help, and a short Hopper run per seed that skips a finished
# seed when started again.
if(NASRL_BUILD_TESTS AND TARGET ppo_mujoco)
  add_test(NAME ppo_mujoco_help
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/common/test_help.sh $<TARGET_FILE:ppo_mujoco>
                   Run Evaluation ${nasrl_ppo})
  set(nasrl_mujoco_out ${CMAKE_CURRENT_BINARY_DIR}/ppo_mujoco_test)
  add_test(NAME ppo_mujoco_trains_and_skips_finished_seeds
           COMMAND bash -c "rm -rf \"$OUT\" && \"$0\" \"$@\" && \"$0\" \"$@\""
                   $<TARGET_FILE:ppo_mujoco> --env hopper --seeds 1 2 --steps 2048 --num-envs 8
                   --rollout-steps 128 --eval-episodes 2 --progress false --out ${nasrl_mujoco_out})
  set_tests_properties(ppo_mujoco_trains_and_skips_finished_seeds PROPERTIES
                       ENVIRONMENT OUT=${nasrl_mujoco_out}
                       PASS_REGULAR_EXPRESSION "seed 2 is done.*\"mean_std\"")
endif()

# The main job checks its flags before it trains: a bad value gets an error naming the flag.
if(NASRL_BUILD_TESTS AND TARGET hyperppo_quadrotor)
  function(nasrl_main_job_flag_test name expected)
    add_test(NAME main_job_rejects_${name}
             COMMAND hyperppo_quadrotor ${ARGN} --out ${CMAKE_CURRENT_BINARY_DIR}/flag_tests)
    set_tests_properties(main_job_rejects_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${expected}")
  endfunction()
  nasrl_main_job_flag_test(seeds "--seeds 0, expected >= 1" --seeds 0)
  nasrl_main_job_flag_test(negative_distance "--hover-distance -0.1, expected a distance in [(]0, inf[)]"
                           --hover-distance -0.1)
  nasrl_main_job_flag_test(infinite_distance "--hover-distance inf, expected" --hover-distance inf)
  nasrl_main_job_flag_test(crash_rate "--max-crash-rate 0, expected a rate in [(]0, inf[)]"
                           --max-crash-rate 0)
  nasrl_main_job_flag_test(finetune_steps "--finetune-steps -1, expected >= 0" --finetune-steps -1)
  nasrl_main_job_flag_test(stage_lists "--stage-episodes has 1 values and --stage-keep 2"
                           --stage-episodes 20)
  nasrl_main_job_flag_test(finetune_arch "--finetune-archs: .*\"8-x\"" --finetune-archs 8-x)
  nasrl_main_job_flag_test(airframes "--airframes -1, expected >= 0" --airframes -1)
  nasrl_main_job_flag_test(negative_envs "VecEnv: n = -3 environments, expected 1" --envs -3)
  nasrl_main_job_flag_test(space_depths "--space-depths 0 2, expected MIN MAX with 1 <= MIN"
                           --space-depths 0 2)
  nasrl_main_job_flag_test(space_widths "--space-widths: SearchSpace::mlp: width 0, expected positive"
                           --space-widths 0 8)
  nasrl_main_job_flag_test(robust_distance_without_airframes
                           "--robust-distance 0.3 with --airframes 0, expected airframes"
                           --robust-distance 0.3 --airframes 0)
endif()

# hyperppo_walker checks the shared search flags as the main job does (examples/common/search_options.hpp).
if(NASRL_BUILD_TESTS AND TARGET hyperppo_walker)
  add_test(NAME walker_search_rejects_probe_every
           COMMAND hyperppo_walker --probe-every 0 --out ${CMAKE_CURRENT_BINARY_DIR}/flag_tests)
  set_tests_properties(walker_search_rejects_probe_every PROPERTIES
                       PASS_REGULAR_EXPRESSION "--probe-every 0, expected >= 1")
endif()

# ppo_quadrotor --error-integral: the policy and its C export read 21 observations.
if(NASRL_BUILD_TESTS AND TARGET ppo_quadrotor)
  add_test(NAME ppo_quadrotor_observes_error_integral
           COMMAND ppo_quadrotor --error-integral --steps 2048 --num-envs 8 --rollout-steps 256
                   --eval-episodes 2 --progress false
                   --out ${CMAKE_CURRENT_BINARY_DIR}/ppo_quadrotor_error_integral)
  set_tests_properties(ppo_quadrotor_observes_error_integral PROPERTIES
                       PASS_REGULAR_EXPRESSION "\"observation_size\": 21"
                       FIXTURES_SETUP error_integral_policy)
  if(TARGET export_policy)  # and export_policy flies that 21-input policy on an airframe
    add_test(NAME export_policy_flies_error_integral_policy
             COMMAND export_policy
                     ${CMAKE_CURRENT_BINARY_DIR}/ppo_quadrotor_error_integral/policy.ckpt
                     --out ${CMAKE_CURRENT_BINARY_DIR}/export_policy_error_integral --airframes 1
                     --airframe-episodes 2 --nominal-episodes 2)
    set_tests_properties(export_policy_flies_error_integral_policy PROPERTIES
                         FIXTURES_REQUIRED error_integral_policy
                         PASS_REGULAR_EXPRESSION "on 1 randomised airframes.*wrote .*quad_policy_int8.h")
    add_test(NAME export_policy_refuses_goal_shift_for_21_inputs
             COMMAND export_policy
                     ${CMAKE_CURRENT_BINARY_DIR}/ppo_quadrotor_error_integral/policy.ckpt
                     --out ${CMAKE_CURRENT_BINARY_DIR}/export_policy_error_integral --airframes 1
                     --goal-shift)
    set_tests_properties(export_policy_refuses_goal_shift_for_21_inputs PROPERTIES
                         FIXTURES_REQUIRED error_integral_policy
                         PASS_REGULAR_EXPRESSION "--goal-shift: the policy reads 21 inputs, expected the quadrotor's 18")
  endif()
endif()

# ppo_quadrotor --init-policy: training starts from a saved policy (its widths), which must read
# the observation that training gives it.
if(NASRL_BUILD_TESTS AND TARGET ppo_quadrotor)
  add_test(NAME ppo_quadrotor_starts_from_a_policy_file
           COMMAND ppo_quadrotor --init-policy ${PROJECT_SOURCE_DIR}/tests/deploy_flight/data/hover_8.ckpt
                   --steps 2048 --num-envs 8 --rollout-steps 256 --eval-episodes 2 --progress false
                   --out ${CMAKE_CURRENT_BINARY_DIR}/ppo_quadrotor_init_policy)
  set_tests_properties(ppo_quadrotor_starts_from_a_policy_file PROPERTIES
                       PASS_REGULAR_EXPRESSION "\"arch\": \"8\"")
  add_test(NAME ppo_quadrotor_refuses_a_policy_of_other_inputs
           COMMAND ppo_quadrotor --init-policy ${PROJECT_SOURCE_DIR}/tests/deploy_flight/data/hover_8.ckpt
                   --error-integral --steps 2048 --progress false
                   --out ${CMAKE_CURRENT_BINARY_DIR}/ppo_quadrotor_init_policy_21)
  set_tests_properties(ppo_quadrotor_refuses_a_policy_of_other_inputs PROPERTIES
                       PASS_REGULAR_EXPRESSION "reads 18 observations, expected 21")
endif()

# export_policy on the committed 8-neuron hover policy: the headers, then one airframe.
if(NASRL_BUILD_TESTS AND TARGET export_policy)
  add_test(NAME export_policy_writes_headers
           COMMAND export_policy ${PROJECT_SOURCE_DIR}/tests/deploy_flight/data/hover_8.ckpt
                   --out ${CMAKE_CURRENT_BINARY_DIR}/export_policy_test --airframes 1
                   --airframe-episodes 2 --nominal-episodes 2)
  set_tests_properties(export_policy_writes_headers PROPERTIES
                       PASS_REGULAR_EXPRESSION
                       "on 1 randomised airframes.*within 0.35 m and 5 % crashes: [01] of 1 airframes.*wrote .*quad_policy_int8.h")
  add_test(NAME export_policy_flies_with_goal_shift
           COMMAND export_policy ${PROJECT_SOURCE_DIR}/tests/deploy_flight/data/hover_8.ckpt
                   --out ${CMAKE_CURRENT_BINARY_DIR}/export_policy_goal_shift --airframes 1
                   --airframe-episodes 2 --nominal-episodes 2 --goal-shift)
  set_tests_properties(export_policy_flies_with_goal_shift PROPERTIES
                       PASS_REGULAR_EXPRESSION "8 [(]goal shift[)] on 1 randomised airframes")
  add_test(NAME export_policy_rejects_crash_limit_above_one
           COMMAND export_policy ${PROJECT_SOURCE_DIR}/tests/deploy_flight/data/hover_8.ckpt
                   --airframe-crash-limit 1.5)
  set_tests_properties(export_policy_rejects_crash_limit_above_one PROPERTIES
                       PASS_REGULAR_EXPRESSION "--airframe-crash-limit: Value 1.5 not in range")
  add_test(NAME export_policy_rejects_missing_file
           COMMAND export_policy ${CMAKE_CURRENT_BINARY_DIR}/no_such_policy.ckpt)
  set_tests_properties(export_policy_rejects_missing_file PROPERTIES
                       PASS_REGULAR_EXPRESSION "export_policy: .*no_such_policy.ckpt")
endif()

# sparse_walker and darts_walker: a study stopped by a signal (or killed) continues bitwise
# where it stopped (<example>/test_resume.sh).
foreach(study sparse_walker darts_walker)
  if(NASRL_BUILD_TESTS AND TARGET ${study})
    add_test(NAME ${study}_resumes
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${study}/test_resume.sh
                     $<TARGET_FILE:${study}> ${CMAKE_CURRENT_BINARY_DIR}/${study}_resume)
    set_tests_properties(${study}_resumes PROPERTIES
                         PASS_REGULAR_EXPRESSION "equals the uninterrupted one")
  endif()
endforeach()

# darts_quadrotor, darts_pendulum: random search spends the supernet search's env steps; the
# spread cells are the same for every seed; finished methods are skipped
# (common/test_darts_study.sh).
foreach(study darts_quadrotor darts_pendulum)
  if(NASRL_BUILD_TESTS AND TARGET ${study})
    add_test(NAME ${study}_study
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/common/test_darts_study.sh
                     $<TARGET_FILE:${study}> ${CMAKE_CURRENT_BINARY_DIR}/${study}_study)
    set_tests_properties(${study}_study PROPERTIES
                         PASS_REGULAR_EXPRESSION "spends equal env steps and skips what is done")
  endif()
endforeach()

# darts_walker: a finished method of a seed is not run again when the study is started again.
if(NASRL_BUILD_TESTS AND TARGET darts_walker)
  set(nasrl_darts_out ${CMAKE_CURRENT_BINARY_DIR}/darts_walker_skip)
  add_test(NAME darts_walker_skips_finished_methods
           COMMAND bash -c "rm -rf \"$STUDY\" && \"$0\" \"$@\" && \"$0\" \"$@\""
                   $<TARGET_FILE:darts_walker> --methods mlp --seeds 1 --retrain-steps 512
                   --num-envs 2 --rollout-steps 256 --eval-episodes 1 --out ${nasrl_darts_out})
  set_tests_properties(darts_walker_skips_finished_methods PROPERTIES
                       ENVIRONMENT STUDY=${nasrl_darts_out}
                       PASS_REGULAR_EXPRESSION "mlp of seed 1 is done, skipped")
endif()
