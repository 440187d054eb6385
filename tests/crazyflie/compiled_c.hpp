#pragma once
// The Crazyflie app's plain C part (firmware/crazyflie/src) and exported policy headers compiled
// by the host's C compiler (the firmware's gnu11, warnings as errors, no FP contraction) into a
// shared object and loaded, so that the tests call the C code itself.

#include <dlfcn.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "../support/compiled_policy.hpp"

extern "C" {
#include "nasrl_observation.h"
}

namespace nasrl_crazyflie_test {

namespace fs = std::filesystem;

inline const std::string c_flags =
    "-std=gnu11 -Wall -Wextra -Wpedantic -Werror -Wdouble-promotion -O2 -ffp-contract=off";

struct CompileResult {
  bool ok = false;
  std::string log;
};

// `compiler` `flags` `source`; the output is kept in `dir`.
inline CompileResult run_compiler(const std::string& compiler, const std::string& flags,
                                  const fs::path& source, const fs::path& dir,
                                  const std::string& label) {
  const fs::path log = dir / (label + "_cc.log");
  const std::string command =
      compiler + " " + flags + " '" + source.string() + "' > '" + log.string() + "' 2>&1";
  const bool ok = std::system(command.c_str()) == 0;
  return {ok, nasrl_test::read_text(log)};
}

// The macros the app's Makefile defines for nasrl_policy.h: the header, its name, in capitals.
inline std::string policy_flags(const fs::path& header, const std::string& name) {
  std::string upper = name;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return "-I'" NASRL_APP_SOURCE "' -DNASRL_POLICY_HEADER='\"" + fs::absolute(header).string() +
         "\"' -DNASRL_POLICY_NAME=" + name + " -DNASRL_POLICY_MACRO=" + upper;
}

// app_policy(obs, act): the policy as the controller calls it (nasrl_policy_act is static inline).
inline fs::path write_policy_wrapper(const fs::path& dir) {
  const fs::path source = dir / "app_policy.c";
  std::ofstream(source) << "#include \"nasrl_policy.h\"\n"
                           "void app_policy(const float* obs, float* act);\n"
                           "void app_policy(const float* obs, float* act) {\n"
                           "  nasrl_policy_act(obs, act);\n}\n";
  return source;
}

class SharedLibrary {
 public:
  // Compiles `source` with c_flags and `flags` into a shared object in `dir`; throws
  // std::runtime_error with the compiler's output when it does not compile.
  SharedLibrary(const fs::path& source, const std::string& flags, const fs::path& dir,
                const std::string& label) {
    const fs::path library = dir / (label + ".so");
    const CompileResult built =
        run_compiler("cc", c_flags + " " + flags + " -shared -fPIC -o '" + library.string() + "'",
                     source, dir, label);
    if (!built.ok) throw std::runtime_error("cc failed on " + source.string() + ":\n" + built.log);
    handle_ = ::dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_ == nullptr) throw std::runtime_error(std::string("dlopen: ") + ::dlerror());
  }
  SharedLibrary(const SharedLibrary&) = delete;
  SharedLibrary& operator=(const SharedLibrary&) = delete;
  ~SharedLibrary() { ::dlclose(handle_); }

  template <class Function>
  Function* function(const char* name) const {
    void* symbol = ::dlsym(handle_, name);
    if (symbol == nullptr) throw std::runtime_error(std::string(name) + " not found");
    return reinterpret_cast<Function*>(symbol);
  }

 private:
  void* handle_ = nullptr;
};

// The app's C part with the policy header `header` (named `name`) bound by nasrl_policy.h.
struct App {
  App(const fs::path& dir, const fs::path& header, const std::string& name)
      : library(write_policy_wrapper(dir),
                policy_flags(header, name) + " '" NASRL_APP_SOURCE "/nasrl_observation.c'", dir,
                "app") {}

  SharedLibrary library;
  decltype(&nasrl_observation) observation =
      library.function<decltype(nasrl_observation)>("nasrl_observation");
  decltype(&nasrl_goal_shift_reset) reset =
      library.function<decltype(nasrl_goal_shift_reset)>("nasrl_goal_shift_reset");
  decltype(&nasrl_goal_shift_apply) shift =
      library.function<decltype(nasrl_goal_shift_apply)>("nasrl_goal_shift_apply");
  decltype(&nasrl_thrust_fractions) thrust_fractions =
      library.function<decltype(nasrl_thrust_fractions)>("nasrl_thrust_fractions");
  void (*policy)(const float*, float*) = library.function<void(const float*, float*)>("app_policy");
};

}  // namespace nasrl_crazyflie_test
