# Build step of peer_rltools_ppo_pendulum (benchmarks/CMakeLists.txt), run as
#   cmake -DSNAPSHOT=<rl-tools .tar.gz> -DDIR=<folder in the build tree> -P rltools_patch.cmake
# It unpacks the snapshot into DIR/rl-tools and writes DIR/training.cpp: RLtools' PPO Pendulum
# program (src/rl/environments/pendulum/ppo/cpu/training.cpp) with these changes only, each
# marked "nasrl patch" in the output:
# 1. <rl_tools/nn/operations_cpu_mux.h> right after the Adam instance header, the include order
#    of RLtools' own zoo programs. The file as it stands never includes it, and then its dense
#    layers silently run RLtools' generic kernels instead of OpenBLAS's (several times slower).
# 2. The seed loop runs the seeds given on the command line (upstream: seed 0 only), parsed by
#    rltools_patch.hpp, which the file now includes first.
# 3. The training time is read as the training loop ends, before the 1000-episode evaluation.
# 4. After RLtools prints the final return, one machine-readable line per seed.
# Each change is anchored on text that must occur exactly once: a snapshot whose program differs
# fails the build rather than being measured unpatched.

file(REMOVE_RECURSE ${DIR}/rl-tools)
file(ARCHIVE_EXTRACT INPUT ${SNAPSHOT} DESTINATION ${DIR})
set(program ${DIR}/rl-tools/src/rl/environments/pendulum/ppo/cpu/training.cpp)
if(NOT EXISTS ${program})
  message(FATAL_ERROR "${SNAPSHOT} does not unpack to rl-tools/ with its PPO Pendulum program")
endif()
file(READ ${program} text)

function(replace_once old new)
  string(FIND "${text}" "${old}" first)
  string(FIND "${text}" "${old}" last REVERSE)
  if(first EQUAL -1 OR NOT first EQUAL last)
    message(FATAL_ERROR "RLtools' training.cpp has not exactly one\n${old}\n(rl-tools changed?)")
  endif()
  string(REPLACE "${old}" "${new}" text "${text}")
  set(text "${text}" PARENT_SCOPE)
endfunction()

set(adam [[#include <rl_tools/nn/optimizers/adam/instance/operations_generic.h>
]])
replace_once("${adam}" "${adam}#include <rl_tools/nn/operations_cpu_mux.h> // nasrl patch\n")

replace_once([[for (TI seed=0; seed < 1; seed++){]]
             [[const nasrl_peer::Seeds nasrl_seeds(argc, argv); // nasrl patch
    for (TI seed=nasrl_seeds.first; seed < nasrl_seeds.end; seed++){ // nasrl patch]])

set(loop [[    while(!rlt::step(device, ts)){
    }
]])
set(train_end [[
    const double nasrl_train_s = nasrl_peer::seconds_since(ts.start_time); // nasrl patch
]])
replace_once("${loop}" "${loop}${train_end}")

set(final [[    rlt::log(device, device.logger, "Final return: ", result.returns_mean);
]])
set(report [[    nasrl_peer::report(seed, nasrl_train_s, // nasrl patch
                       ts.step * LOOP_CONFIG::ENVIRONMENT_STEPS_PER_LOOP_STEP, result.returns_mean);
]])
replace_once("${final}" "${final}${report}")

file(WRITE ${DIR}/training.cpp "#include \"rltools_patch.hpp\" // nasrl patch\n${text}")
