// nasrl.Error, PpoConfig, SearchSpace / Architecture, ObsNorm and Policy.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <sstream>

#include <nasrl/arch/search_space.hpp>
#include <nasrl/core/error.hpp>
#include <nasrl/pipeline/seed_streams.hpp>
#include <nasrl/rl/config.hpp>
#include <nasrl/rl/config_json.hpp>
#include <nasrl/rl/trainer.hpp>

#include "bindings.hpp"

namespace nasrl::python {

py::array_t<double> rows_of_columns(const double* data, Index rows, Index cols) {
  py::array_t<double> out({rows, cols});
  std::copy(data, data + rows * cols, out.mutable_data());
  return out;
}

Eigen::Map<const Matrix<double>> columns_of(const DoubleArray& array, Index width,
                                            const char* who) {
  const bool vector = array.ndim() == 1 && array.shape(0) == width;
  const bool batch = array.ndim() == 2 && array.shape(1) == width;
  if (!vector && !batch) {
    std::string shape;
    for (py::ssize_t d = 0; d < array.ndim(); ++d) {
      if (d > 0) shape += ", ";
      shape += std::to_string(array.shape(d));
    }
    core::fail(who, ": array of shape (", shape, "), expected (", width, ",) or (n, ", width, ")");
  }
  const Index cols = vector ? 1 : static_cast<Index>(array.shape(0));
  return {array.data(), width, cols};
}

namespace {

// JSON is the one conversion between Python values and PpoConfig fields, so that attributes,
// dicts and files share config_from_json's checks and error texts. Each field is converted alone,
// so that a value JSON cannot hold (NaN, infinity, an object json cannot write) is refused naming
// its key; Python's json writes NaN as the invalid token NaN by default.
nlohmann::json json_of(const py::dict& fields) {
  const py::object dumps = py::module_::import("json").attr("dumps");
  nlohmann::json json = nlohmann::json::object();
  for (const auto& [key, value] : fields) {
    const auto name = py::str(key).cast<std::string>();
    try {
      json[name] =
          nlohmann::json::parse(dumps(value, py::arg("allow_nan") = false).cast<std::string>());
    } catch (const py::error_already_set& error) {
      if (!error.matches(PyExc_ValueError) && !error.matches(PyExc_TypeError)) throw;
      core::fail("PpoConfig: key '", name, "' has value ", py::repr(value).cast<std::string>(),
                 ", which JSON cannot hold (", py::str(error.value()).cast<std::string>(),
                 "), expected a finite number, a string, a bool or a list of them");
    }
  }
  return json;
}
py::object python_of(const nlohmann::json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}

rl::PpoConfig config_from_dict(const py::dict& fields, const rl::PpoConfig& base) {
  return rl::config_from_json(json_of(fields), base);
}

std::vector<std::string> config_field_names() {
  std::vector<std::string> names;
  rl::PpoConfig config;
  rl::visit_fields(config, [&](const char* name, auto&) { names.emplace_back(name); });
  return names;
}

void bind_config(py::module_& m) {
  py::class_<rl::PpoConfig> config(m, "PpoConfig", R"(PPO and HyperPPO hyperparameters.

Every field of the C++ rl::PpoConfig is an attribute; enums are strings ("linear", "biased").
Values are checked as the C++ JSON loader checks them, with the same error texts.)");
  config
      .def(py::init([](const py::kwargs& fields) { return config_from_dict(fields, {}); }),
           "PpoConfig(**fields): the reference defaults, then `fields`")
      .def_static(
          "from_dict", [](const py::dict& fields) { return config_from_dict(fields, {}); },
          py::arg("fields"))
      .def("to_dict", [](const rl::PpoConfig& c) { return python_of(rl::to_json(c)); })
      .def_static(
          "from_json",
          [](const std::string& text) { return rl::parse_config(text, "PpoConfig.from_json"); },
          py::arg("text"))
      .def("to_json", [](const rl::PpoConfig& c) { return rl::to_json(c).dump(2); })
      .def_static(
          "load", [](const std::filesystem::path& path) { return rl::load_config(path); },
          py::arg("path"))
      .def(
          "save",
          [](const rl::PpoConfig& c, const std::filesystem::path& path) {
            rl::save_config(c, path);
          },
          py::arg("path"))
      .def(
          "validate", [](const rl::PpoConfig& c, int groups) { rl::validate(c, groups); },
          py::arg("groups") = 1,
          "Raises nasrl.Error (a ValueError) as the trainers would; groups = architectures per "
          "iteration (1 for PPO, meta_batch for HyperPPO)")
      .def("copy", [](const rl::PpoConfig& c) { return c; })
      .def("__copy__", [](const rl::PpoConfig& c) { return c; })
      .def("__deepcopy__", [](const rl::PpoConfig& c, const py::dict&) { return c; })
      .def("__eq__", [](const rl::PpoConfig& a,
                        const rl::PpoConfig& b) { return rl::to_json(a) == rl::to_json(b); })
      .def("__repr__", [](const rl::PpoConfig& c) {
        std::ostringstream out;
        out << c;
        return out.str();
      });
  for (const std::string& name : config_field_names())
    config.def_property(
        name.c_str(), [name](const rl::PpoConfig& c) { return python_of(rl::to_json(c).at(name)); },
        [name](rl::PpoConfig& c, const py::object& value) {
          py::dict one;
          one[py::str(name)] = value;
          c = config_from_dict(one, c);
        });
  m.attr("PPO_CONFIG_FIELDS") = config_field_names();
  // The named seed streams of a search (nasrl/pipeline/seed_streams.hpp): name -> offset, and the
  // seed of a stream in a run, so that Python draws the episodes the C++ drivers draw.
  py::dict streams;
  std::string names;
  for (const auto& stream : pipeline::stream_offsets) {
    streams[py::str(std::string(stream.name))] = stream.offset;
    names += (names.empty() ? "" : ", ") + std::string(stream.name);
  }
  m.attr("SEED_STREAMS") = streams;
  m.def(
      "stream_seed",
      [names](std::uint64_t seed, const std::string& name) {
        for (const auto& stream : pipeline::stream_offsets)
          if (stream.name == name) return pipeline::stream_seed(seed, stream.stream);
        throw Error("stream_seed: no stream '" + name + "', expected one of " + names);
      },
      py::arg("seed"), py::arg("name"), "the run seed plus the named stream's offset");
}

void bind_arch(py::module_& m) {
  py::class_<arch::Architecture>(m, "Architecture", "An MLP's hidden widths, e.g. 64-32.")
      .def(py::init<std::vector<Index>>(), py::arg("widths"))
      .def_static(
          "parse", [](const std::string& text) { return arch::Architecture::parse(text); },
          py::arg("text"), "'64-32' or 'linear'")
      .def_property_readonly("widths", &arch::Architecture::widths)
      .def_property_readonly("depth", &arch::Architecture::depth)
      .def(
          "num_params",
          [](const arch::Architecture& a, Index obs_dim, Index act_dim) {
            return a.num_params(obs_dim, act_dim);
          },
          py::arg("obs_dim"), py::arg("act_dim"))
      .def("__str__", &arch::Architecture::to_string)
      .def("__repr__",
           [](const arch::Architecture& a) { return "Architecture('" + a.to_string() + "')"; })
      .def("__eq__", [](const arch::Architecture& a, const arch::Architecture& b) {
        return a.widths() == b.widths();
      });

  py::class_<arch::SearchSpace>(m, "SearchSpace", "The architectures a HyperPPO run trains.")
      .def_static(
          "mlp",
          [](std::vector<Index> widths, int max_depth, int min_depth, Index obs_dim,
             Index act_dim) {
            return arch::SearchSpace::mlp(std::move(widths), max_depth, min_depth,
                                          {.obs_dim = obs_dim, .act_dim = act_dim});
          },
          py::arg("widths") = std::vector<Index>{4, 8, 16, 32, 64, 128, 256},
          py::arg("max_depth") = 4, py::arg("min_depth") = 1, py::arg("obs_dim") = 1,
          py::arg("act_dim") = 1,
          "Every MLP with min_depth..max_depth hidden layers of the given widths, ordered by "
          "parameter count for obs_dim inputs and act_dim outputs")
      .def_static("from_list", &arch::SearchSpace::from_list, py::arg("architectures"))
      .def("__len__", &arch::SearchSpace::size)
      .def("__getitem__",
           [](const arch::SearchSpace& space, std::size_t i) {
             if (i >= space.size()) throw py::index_error("SearchSpace index out of range");
             return space.at(i);
           })
      .def("__contains__", &arch::SearchSpace::contains)
      .def("index_of", &arch::SearchSpace::index_of, py::arg("architecture"))
      .def_property_readonly("min_depth", &arch::SearchSpace::min_depth)
      .def_property_readonly("max_depth", &arch::SearchSpace::max_depth)
      .def_property_readonly("max_width", &arch::SearchSpace::max_width);
}

void bind_policy(py::module_& m) {
  py::class_<ObsNorm>(m, "ObsNorm", "Running observation statistics (mean, variance, count).")
      .def_property_readonly("size", &ObsNorm::size)
      .def_property_readonly("count", &ObsNorm::count)
      .def_property_readonly("clip", &ObsNorm::clip)
      .def_property_readonly("epsilon", &ObsNorm::epsilon)
      .def_property_readonly(
          "mean", [](const ObsNorm& n) { return DoubleArray(n.size(), n.mean().data()); })
      .def_property_readonly("variance",
                             [](const ObsNorm& n) {
                               const Vector<double> variance = n.variance();
                               return DoubleArray(n.size(), variance.data());
                             })
      .def(
          "normalize",
          [](const ObsNorm& n, const DoubleArray& obs) {
            const auto columns = columns_of(obs, n.size(), "ObsNorm.normalize");
            Matrix<double> out(columns.rows(), columns.cols());
            n.normalize(columns, out);
            if (obs.ndim() == 1) return DoubleArray(n.size(), out.data());
            return DoubleArray(rows_of_columns(out.data(), out.cols(), out.rows()));
          },
          py::arg("obs"), "(obs - mean) / sqrt(var + eps), clipped to [-clip, clip]");

  py::class_<Policy>(m, "Policy", R"(A ReLU MLP policy with the observation statistics it was
trained with. policy(obs) normalises obs, shape (obs_dim,) or (n, obs_dim), and returns the
action means, (act_dim,) or (n, act_dim) float64, the deterministic action.)")
      .def(
          "__call__",
          [](Policy& p, const DoubleArray& obs) {
            const auto columns = columns_of(obs, p.mlp.input_size(), "Policy");
            Matrix<double> actions;
            {
              py::gil_scoped_release release;
              const std::lock_guard lock(p.forward_mutex);
              Batch<float> inputs(columns.rows(), columns.cols());
              p.obs_norm.normalize(columns, inputs);
              actions = p.mlp.forward(inputs).cast<double>();
            }
            if (obs.ndim() == 1) return DoubleArray(actions.rows(), actions.data());
            return DoubleArray(rows_of_columns(actions.data(), actions.cols(), actions.rows()));
          },
          py::arg("obs"))
      .def_property_readonly("obs_dim", [](const Policy& p) { return p.mlp.input_size(); })
      .def_property_readonly("act_dim", [](const Policy& p) { return p.mlp.output_size(); })
      .def_property_readonly("hidden_widths", [](const Policy& p) { return p.mlp.hidden_widths(); })
      .def_property_readonly(
          "num_params",
          [](Policy& p) {
            Index count = 0;
            p.mlp.visit_params([&](auto& param) { count += param.value.size(); });
            return count;
          })
      .def_property_readonly("obs_norm", [](const Policy& p) { return p.obs_norm; })
      .def("__repr__", [](const Policy& p) {
        return "Policy(" + std::to_string(p.mlp.input_size()) + " -> " +
               arch::Architecture(p.mlp.hidden_widths()).to_string() + " -> " +
               std::to_string(p.mlp.output_size()) + ")";
      });
}

}  // namespace

void bind_core(py::module_& m) {
  const auto error = py::register_exception<Error>(m, "Error", PyExc_ValueError);
  py::register_exception<rl::TrainingDiverged>(m, "TrainingDiverged", error.ptr());
  bind_config(m);
  bind_arch(m);
  bind_policy(m);
}

}  // namespace nasrl::python
