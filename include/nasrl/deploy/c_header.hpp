#pragma once
// export_c_header: writes one policy as a self-contained C99 header for microcontroller firmware
// (e.g. the Crazyflie 2.1 of HyperPPO §IV-D). The header holds the weights, biases and the
// observation normaliser as `static const float` arrays and one function
//
//   static inline void NAME_act(const float obs[NAME_OBS_DIM], float act[NAME_ACT_DIM]);
//
// that normalises the observation exactly as rl::RunningNorm does (including the clip), runs the
// MLP (ReLU hidden layers, linear output) through (at most) two stack buffers of the widest layer,
// and clips the actions to [-1, 1]. No include, no libm, no heap: it compiles with `cc -std=c99
// -Wall -Wextra -Werror`. Floats are printed with %.9g, which round-trips a float.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/rl/running_norm.hpp"

namespace nasrl::deploy {

struct ExportOptions {
  // What the policy may use in total (constant arrays + stack buffers). Default: the 192 KiB of
  // the Crazyflie 2.1's STM32F405 (seed 000 §IV-D).
  std::size_t ram_budget_bytes = 192 * 1024;
};

struct ExportReport {
  Index params = 0;              // weights + biases of the MLP
  std::size_t weight_bytes = 0;  // all constant arrays: weights, biases, obs mean and inv-std
  std::size_t stack_bytes = 0;   // the activation buffers of NAME_act
  std::size_t total_bytes = 0;   // weight_bytes + stack_bytes, checked against the budget
};

namespace detail {

// RunningNorm's default epsilon in (x - mean) / sqrt(var + epsilon); RunningNorm has no accessor
// for it, so a normaliser built with another epsilon would be exported with this one.
inline constexpr double running_norm_epsilon = 1e-8;

inline bool is_c_identifier(std::string_view name) {
  static constexpr std::string_view keywords[] = {
      "auto",     "break",  "case",   "char",     "const",     "continue", "default",  "do",
      "double",   "else",   "enum",   "extern",   "float",     "for",      "goto",     "if",
      "inline",   "int",    "long",   "register", "restrict",  "return",   "short",    "signed",
      "sizeof",   "static", "struct", "switch",   "typedef",   "union",    "unsigned", "void",
      "volatile", "while",  "_Bool",  "_Complex", "_Imaginary"};
  if (name.empty()) return false;
  const auto letter = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
  };
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  if (!letter(name[0])) return false;
  for (char c : name)
    if (!letter(c) && !digit(c)) return false;
  for (std::string_view keyword : keywords)
    if (name == keyword) return false;
  return true;
}

inline std::string upper(std::string text) {
  for (char& c : text)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return text;
}

// A C float literal that reads back as exactly `value` (which must be finite).
inline std::string float_literal(float value) {
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%.9g", static_cast<double>(value));
  std::string literal = digits;
  if (literal.find_first_of(".e") == std::string::npos) literal += ".0";
  return literal + "f";
}

template <class Derived>
void write_array(std::ostream& out, const std::string& declaration,
                 const Eigen::MatrixBase<Derived>& values, const char* what) {
  out << "static const float " << declaration << " = {";
  for (Index i = 0; i < values.size(); ++i) {
    const auto value = static_cast<float>(values(i));
    core::require(std::isfinite(value), "export_c_header: ", what, " entry ", i, " is ", value,
                  ", expected a finite value");
    out << (i % 6 == 0 ? "\n    " : " ") << float_literal(value)
        << (i + 1 < values.size() ? "," : "");
  }
  out << "};\n";
}

}  // namespace detail

template <class Scalar, int Dim>
ExportReport export_c_header(const nn::DynamicMlp<Scalar, nn::Relu>& policy,
                             const rl::RunningNorm<Dim>& obs_norm,
                             const std::filesystem::path& path, const std::string& name,
                             ExportOptions options = {}) {
  core::require(detail::is_c_identifier(name), "export_c_header: name '", name,
                "' is not a C identifier, expected [A-Za-z_][A-Za-z0-9_]* and not a C keyword");
  const Index obs_dim = policy.input_size();
  const Index act_dim = policy.output_size();
  core::require(obs_norm.size() == obs_dim, "export_c_header: observation normaliser of size ",
                obs_norm.size(), ", expected the policy's input size ", obs_dim);

  const std::vector<Index> hidden = policy.hidden_widths();
  Index buffer_width = obs_dim;
  ExportReport report;
  for (std::size_t layer = 0; layer < policy.num_layers(); ++layer) {
    report.params += policy.weight(layer).size() + policy.bias(layer).size();
    if (layer + 1 < policy.num_layers())
      buffer_width = std::max(buffer_width, policy.weight(layer).rows());
  }
  report.weight_bytes = static_cast<std::size_t>(report.params + 2 * obs_dim) * sizeof(float);
  // A linear policy reads the normalised observation straight into the output layer.
  const Index buffers = policy.num_layers() > 1 ? 2 : 1;
  report.stack_bytes = static_cast<std::size_t>(buffers * buffer_width) * sizeof(float);
  report.total_bytes = report.weight_bytes + report.stack_bytes;
  core::require(report.total_bytes <= options.ram_budget_bytes, "export_c_header: policy '", name,
                "' needs ", report.total_bytes, " bytes (", report.weight_bytes,
                " of constant arrays + ", report.stack_bytes,
                " of stack), above the RAM budget of ", options.ram_budget_bytes, " bytes");

  std::string shape = std::to_string(obs_dim);
  std::string architecture;
  for (Index width : hidden) {
    shape += " -> " + std::to_string(width);
    if (!architecture.empty()) architecture += '-';
    architecture += std::to_string(width);
  }
  shape += " -> " + std::to_string(act_dim);
  if (architecture.empty()) architecture = "none (linear policy)";

  const std::string macro = detail::upper(name);
  const std::string obs_macro = macro + "_OBS_DIM";
  const std::string act_macro = macro + "_ACT_DIM";
  std::ostringstream out;
  out << "/* " << name << ": policy exported by nasrl::deploy::export_c_header. Do not edit.\n"
      << " *\n"
      << " * Hidden layers: " << architecture << " (ReLU); output linear, clipped to [-1, 1].\n"
      << " * Shape: " << shape << "\n"
      << " * Parameters: " << report.params << "\n"
      << " * Constant arrays (weights, biases, observation mean and 1/std): " << report.weight_bytes
      << " bytes\n"
      << " * Stack of " << name << "_act (" << buffers << " buffer(s) of " << buffer_width
      << " floats): " << report.stack_bytes << " bytes\n"
      << " * Total: " << report.total_bytes << " bytes (budget " << options.ram_budget_bytes
      << ")\n"
      << " *\n"
      << " * act = clip(MLP(clip((obs - mean) * inv_std, -OBS_CLIP, OBS_CLIP)), -1, 1)\n"
      << " */\n"
      << "#ifndef " << macro << "_H\n"
      << "#define " << macro << "_H\n\n"
      << "#define " << obs_macro << " " << obs_dim << "\n"
      << "#define " << act_macro << " " << act_dim << "\n"
      << "#define " << macro << "_OBS_CLIP "
      << detail::float_literal(static_cast<float>(obs_norm.clip())) << "\n\n";

  const Vector<double> inv_std =
      (obs_norm.variance().array() + detail::running_norm_epsilon).rsqrt().matrix();
  detail::write_array(out, name + "_obs_mean[" + obs_macro + "]", obs_norm.mean(),
                      "observation mean");
  detail::write_array(out, name + "_obs_inv_std[" + obs_macro + "]", inv_std, "observation 1/std");
  for (std::size_t layer = 0; layer < policy.num_layers(); ++layer) {
    const auto& weight = policy.weight(layer).value;
    const std::string index = std::to_string(layer);
    // Row-major flat storage: W[r * in + c], the order the C loop reads it in.
    const Matrix<Scalar> row_major = weight.transpose();
    detail::write_array(out,
                        name + "_W" + index + "[" + std::to_string(weight.rows()) + " * " +
                            std::to_string(weight.cols()) + "]",
                        row_major.reshaped(), ("weight of layer " + index).c_str());
    detail::write_array(out, name + "_b" + index + "[" + std::to_string(weight.rows()) + "]",
                        policy.bias(layer).value.col(0), ("bias of layer " + index).c_str());
  }

  const std::string clip = macro + "_OBS_CLIP";
  out << "\nstatic inline void " << name << "_act(const float obs[" << obs_macro << "], float act["
      << act_macro << "]) {\n"
      << "  float a[" << buffer_width << "];\n";
  if (buffers == 2) out << "  float b[" << buffer_width << "];\n";
  out << "  int i, j;\n"
      << "  for (i = 0; i < " << obs_macro << "; ++i) {\n"
      << "    const float z = (obs[i] - " << name << "_obs_mean[i]) * " << name
      << "_obs_inv_std[i];\n"
      << "    a[i] = z > " << clip << " ? " << clip << " : (z < -" << clip << " ? -" << clip
      << " : z);\n"
      << "  }\n";
  const char* input = "a";
  const char* output = "b";
  for (std::size_t layer = 0; layer < policy.num_layers(); ++layer) {
    const auto& weight = policy.weight(layer).value;
    const bool last = layer + 1 == policy.num_layers();
    const std::string index = std::to_string(layer);
    out << "  /* layer " << index << ": " << weight.cols() << " -> " << weight.rows()
        << (last ? ", linear, clipped to [-1, 1] */\n" : ", ReLU */\n") << "  for (i = 0; i < "
        << weight.rows() << "; ++i) {\n"
        << "    float sum = " << name << "_b" << index << "[i];\n"
        << "    for (j = 0; j < " << weight.cols() << "; ++j) sum += " << name << "_W" << index
        << "[i * " << weight.cols() << " + j] * " << input << "[j];\n";
    if (last)
      out << "    act[i] = sum > 1.0f ? 1.0f : (sum < -1.0f ? -1.0f : sum);\n";
    else
      out << "    " << output << "[i] = sum > 0.0f ? sum : 0.0f;\n";
    out << "  }\n";
    std::swap(input, output);
  }
  out << "}\n\n#endif /* " << macro << "_H */\n";

  std::filesystem::path temp = path;
  temp += ".tmp";
  {
    std::ofstream file(temp, std::ios::trunc);
    core::require(static_cast<bool>(file), "export_c_header: cannot open '", temp.string(),
                  "' for writing");
    file << out.str();
    file.flush();
    core::require(static_cast<bool>(file), "export_c_header: writing '", temp.string(), "' failed");
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  core::require(!error, "export_c_header: renaming '", temp.string(), "' to '", path.string(),
                "' failed: ", error.message());
  return report;
}

}  // namespace nasrl::deploy
