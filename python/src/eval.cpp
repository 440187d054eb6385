// nasrl.eval (result tables, selection, survival curve, Pareto front) and nasrl.deploy (C header
// export, policy files).
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <nasrl/deploy/c_header.hpp>
#include <nasrl/deploy/policy_file.hpp>
#include <nasrl/eval/selection.hpp>
#include <nasrl/eval/table.hpp>

#include "bindings.hpp"

namespace nasrl::python {

namespace {

eval::Normalisation normalisation_of(const std::string& name) {
  if (name == "min_max") return eval::Normalisation::min_max;
  if (name == "raw_ratio") return eval::Normalisation::raw_ratio;
  core::fail("select_thresholds: normalisation '", name, "', expected 'min_max' or 'raw_ratio'");
}

deploy::WeightFormat format_of(const std::string& name) {
  if (name == "float32") return deploy::WeightFormat::float32;
  if (name == "int8") return deploy::WeightFormat::int8;
  core::fail("export_c_header: format '", name, "', expected 'float32' or 'int8'");
}

}  // namespace

void bind_eval(py::module_& m) {
  auto e = m.def_submodule("eval", "Evaluation results and the selection of small architectures");
  py::class_<eval::ArchitectureResult>(e, "ArchitectureResult",
                                       "One evaluated architecture (a row of a result table)")
      .def(py::init<>())
      .def_readwrite("index", &eval::ArchitectureResult::index)
      .def_readwrite("arch", &eval::ArchitectureResult::arch)
      .def_readwrite("params", &eval::ArchitectureResult::params)
      .def_readwrite("mean_return", &eval::ArchitectureResult::mean_return)
      .def_readwrite("std_return", &eval::ArchitectureResult::std_return)
      .def_readwrite("episodes", &eval::ArchitectureResult::episodes)
      .def_readwrite("metrics", &eval::ArchitectureResult::metrics)
      .def("__repr__", [](const eval::ArchitectureResult& r) {
        return "ArchitectureResult(arch='" + r.arch + "', params=" + std::to_string(r.params) +
               ", mean_return=" + eval::detail::csv_number(r.mean_return) + ")";
      });

  py::class_<eval::Selection>(e, "Selection", "The max and the X % picks of select_thresholds")
      .def_readonly("max", &eval::Selection::max)
      .def_readonly("picks", &eval::Selection::picks)
      .def_readonly("thresholds", &eval::Selection::thresholds)
      .def("at", &eval::Selection::at, py::arg("percent"));

  e.def(
      "select_thresholds",
      [](const eval::ResultTable& table, const std::vector<int>& percents,
         const std::string& normalisation) {
        return eval::select_thresholds(table, percents, normalisation_of(normalisation));
      },
      py::arg("table"), py::arg("percents") = std::vector<int>{90, 80, 70, 60, 50},
      py::arg("normalisation") = "min_max",
      "For each X the fewest-parameter architecture reaching X % of the best mean return");
  e.def(
      "survival_curve",
      [](const eval::ResultTable& table, std::size_t num_points) {
        std::vector<std::pair<double, std::size_t>> points;
        for (const auto& point : eval::survival_curve(table, num_points))
          points.emplace_back(point.reward, point.architectures);
        return points;
      },
      py::arg("table"), py::arg("num_points") = 100,
      "[(reward, architectures reaching it)] for num_points evenly spaced rewards");
  e.def("pareto_front", &eval::pareto_front, py::arg("table"),
        "Rows by parameters ascending, each with a higher return than every smaller one");
  e.def(
      "write_csv",
      [](const eval::ResultTable& table, const std::filesystem::path& path) {
        eval::write_csv(table, path);
      },
      py::arg("table"), py::arg("path"));
}

void bind_deploy(py::module_& m) {
  auto d = m.def_submodule("deploy", "Policies for the microcontroller");
  d.def(
      "export_c_header",
      [](const Policy& policy, const ObsNorm& obs_norm, const std::filesystem::path& path,
         const std::string& name, const std::string& format, std::size_t flash_budget_bytes,
         std::size_t ram_budget_bytes) {
        const deploy::ExportReport report =
            deploy::export_c_header(policy.mlp, obs_norm, path, name,
                                    {.format = format_of(format),
                                     .flash_budget_bytes = flash_budget_bytes,
                                     .ram_budget_bytes = ram_budget_bytes});
        py::dict out;
        out["params"] = report.params;
        out["parameter_bytes"] = report.parameter_bytes;
        out["normaliser_bytes"] = report.normaliser_bytes;
        out["flash_bytes"] = report.flash_bytes;
        out["stack_bytes"] = report.stack_bytes;
        return out;
      },
      py::arg("policy"), py::arg("obs_norm"), py::arg("path"), py::arg("name"),
      py::arg("format") = "float32",
      py::arg("flash_budget_bytes") = deploy::ExportOptions{}.flash_budget_bytes,
      py::arg("ram_budget_bytes") = deploy::ExportOptions{}.ram_budget_bytes,
      "Writes NAME_act(obs, act) as a self-contained C header; returns its byte counts");
  d.def(
      "save_policy",
      [](const Policy& policy, const std::filesystem::path& path) {
        deploy::save_policy(path, policy.mlp, policy.obs_norm);
      },
      py::arg("policy"), py::arg("path"), "The policy and its normaliser as one file");
  d.def(
      "load_policy",
      [](const std::filesystem::path& path) {
        deploy::PolicyFile file = deploy::load_policy(path);
        return Policy(std::move(file.policy), std::move(file.obs_norm));
      },
      py::arg("path"));
}

}  // namespace nasrl::python
