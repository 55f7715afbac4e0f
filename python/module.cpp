// The Python module `ledvae`: the engine in-process, numpy in and out. A thin layer over the functions
// the commands call: keyword options are parsed by the commands' own option tables (cli/command_options.h),
// so a keyword means, defaults and checks what the option of the same name does on the command line.
// Arrays: vertices N x 3 and codes M x latent as float64, faces M x 3 as int32; results own their buffers
// (no copy on the way out); inputs of another dtype or layout are converted once on the way in.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/core/progress.h"
#include "analysis/io/codes.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/model_directory.h"
#include "cli/command_options.h"
#include "encoder/trained_model.h"
#include "viz/render.h"
#include "workflows/encode.h"
#include "workflows/generate.h"
#include "workflows/loaded_model.h"
#include "workflows/register.h"
#include "workflows/scan_screening.h"
#include "workflows/shape_coder.h"
#include "python/arrays.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace pybind11::literals;

namespace ledvae {
namespace {

using namespace python;  // python/arrays.h

py::object json_to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// ---- options: Python keywords as the command's options ------------------------------------------

// {fit_regions: ["nose", "eyes"], features: "on", skip_bad: True} -> --fit-regions=nose,eyes --features=on --skip-bad.
std::vector<std::string> option_arguments(const py::kwargs& kwargs, const std::vector<std::string>& not_for_arrays,
                                          const std::string& function) {
  std::vector<std::string> args;
  for (const auto& [key, value] : kwargs) {
    std::string name = py::str(key);
    for (const std::string& refused : not_for_arrays)
      if (name == refused)
        throw UsageError(function + ": '" + name + "' is for files on the command line; it has no meaning here");
    std::string option = "--" + name;
    for (char& c : option)
      if (c == '_') c = '-';
    if (value.is_none()) continue;
    if (py::isinstance<py::bool_>(value)) {
      if (value.cast<bool>()) args.push_back(option);
      continue;
    }
    std::string text;
    if (py::isinstance<py::str>(value) || py::isinstance<py::int_>(value)) text = py::str(value);
    else if (py::isinstance<py::float_>(value)) text = py::repr(value);
    else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
      for (const auto& item : value) text += (text.empty() ? "" : ",") + std::string(py::isinstance<py::float_>(item) ? py::repr(item) : py::str(item));
    } else if (py::hasattr(value, "__fspath__")) text = py::str(value.attr("__fspath__")());
    else throw UsageError(function + ": '" + name + "' must be a string, number, bool, path or list");
    args.push_back(option + "=" + text);
  }
  return args;
}

po::variables_map parse_as(const std::string& command, po::options_description table, const std::vector<std::string>& args) {
  po::variables_map vm;
  parse_options(command, "", "", table, args, vm);
  return vm;
}

std::string joined(const std::vector<std::string>& words) {
  std::string line;
  for (const auto& w : words) line += (line.empty() ? "" : " ") + w;
  return line;
}

// One registration: its parts by attribute (r.vertices) or by key (r["vertices"]).
struct RegistrationResult {
  py::dict parts;
};

// ---- the model ------------------------------------------------------------------------------------

class Model {
 public:
  Model(const std::string& path, const std::string& device, int threads)
      : dir_(path), loaded_(std::make_unique<LoadedModel>(dir_, parse_device(device), threads)) {
    eigenprojections_ = &loaded_->coder(CodeKind::Eigenprojection);
    unit_ = distance_unit(std::nullopt, loaded_->manifest(), dir_.string());
  }

  std::string path() const { return dir_.string(); }
  std::vector<std::string> regions() const { return eigenprojections_->region_names(); }
  int kappa() const { return eigenprojections_->kappa(); }
  int latent_size() const { return eigenprojections_->latent_size(); }
  std::vector<std::string> latent_names() const { return code_columns(regions(), kappa()); }
  std::string unit() const { return unit_.name; }
  py::object mm_per_unit() const { return unit_.known() ? py::object(py::float_(unit_.mm_per_unit)) : py::object(py::none()); }
  bool trained() const { return loaded_->trained(); }
  py::array_t<double> mean_shape() const { return vertices_array(eigenprojections_->mean_shape()); }
  py::array_t<int> faces() const {
    Faces f = eigenprojections_->template_mesh().F;
    const py::ssize_t rows = f.rows();
    return owned_array(std::move(f), {rows, 3});
  }

  py::object encode(const py::object& vertices, const py::kwargs& kwargs) {
    std::vector<std::string> args = {"--model=" + dir_.string(), "--out=-"};
    for (auto& a : option_arguments(kwargs, {"register", "skip_bad", "template", "scans", "subjects", "files", "out", "model"}, "encode"))
      args.push_back(a);
    const EncodeOptions& options = encode_options_for(args);
    bool single = false;
    std::vector<Vertices> meshes = meshes_from(vertices, "encode: vertices", &single);
    const ScreeningReference& reference = screening(options.codes);
    EncodedMeshes encoded;
    {
      py::gil_scoped_release release;
      std::vector<Mesh> as_meshes;
      std::vector<std::string> names;
      for (size_t i = 0; i < meshes.size(); ++i) {
        as_meshes.push_back(Mesh{std::move(meshes[i]), {}, {}});
        names.push_back(single ? "vertices" : "vertices[" + std::to_string(i) + "]");
      }
      encoded = encode_meshes(*loaded_, reference, std::move(as_meshes), names, options);
    }
    py::object codes = matrix_array(encoded.codes);
    if (single) codes = codes.attr("reshape")(encoded.codes.cols());
    if (!options.with_sigma) return codes;
    py::object sigma = matrix_array(encoded.sigma);
    if (single) sigma = sigma.attr("reshape")(encoded.sigma.cols());
    return py::make_tuple(codes, sigma);
  }

  py::array_t<double> decode(const py::object& codes_object) {
    const py::array any = py::array::ensure(codes_object);
    const bool single = any && any.ndim() == 1;
    const auto a = single ? numeric_array<double>(codes_object, "decode: codes", {latent_size()}, "of shape (latent,)")
                          : numeric_array<double>(codes_object, "decode: codes", {-1, latent_size()}, "of shape (M, latent)");
    const py::ssize_t rows = single ? 1 : a.shape(0);
    const Eigen::MatrixXd z = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(a.data(), rows, latent_size());
    if (!z.allFinite()) throw UsageError("decode: codes: a non-finite value");
    const TrainedModel& net = network();
    std::vector<Vertices> meshes;
    {
      py::gil_scoped_release release;
      meshes = net.generate(z);
    }
    return meshes_array(std::move(meshes), single);
  }

  py::array_t<double> random_codes_of(int count, std::uint64_t seed, double truncation) const {
    return matrix_array(random_codes(count, latent_size(), truncation, seed));
  }

  py::array_t<double> generate(int count, std::uint64_t seed, double truncation) {
    const Eigen::MatrixXd z = random_codes(count, latent_size(), truncation, seed);
    const TrainedModel& net = network();
    std::vector<Vertices> meshes;
    {
      py::gil_scoped_release release;
      meshes = net.generate(z);
    }
    return meshes_array(std::move(meshes), false);
  }

  RegistrationResult register_scan(const py::object& vertices, const py::object& faces, const std::string& name, const py::kwargs& kwargs) {
    std::vector<std::string> args = {"--model=" + dir_.string(), "--out=-"};
    for (auto& a : option_arguments(kwargs, {"scans", "subjects", "files", "out", "model", "skip_bad", "truth", "truth_vertices", "landmarks",
                                             "evaluate_landmarks", "posed_scans", "force"},
                                    "register"))
      args.push_back(a);
    const ScanRegistrar& registrar = this->registrar(args);
    const Mesh scan{vertices_from(vertices, "register: vertices"), faces_from(faces, "register: faces"), {}};
    ScanRegistrar::Result result;
    RegistrationQuality quality;
    {
      py::gil_scoped_release release;
      result = registrar.register_mesh(scan, name);
      quality = registrar.quality(result);
    }
    py::dict out;
    const double unit = registrar.mm_per_unit();
    py::array_t<bool> supported(static_cast<py::ssize_t>(result.fit.supported.size()));
    for (size_t i = 0; i < result.fit.supported.size(); ++i) supported.mutable_at(static_cast<py::ssize_t>(i)) = result.fit.supported[i];
    out["vertices"] = vertices_array(result.fit.registered.V);
    out["faces"] = this->faces();
    out["supported"] = supported;
    out["fit_distance"] = vector_array(result.fit.distance * unit);
    out["unit"] = registrar.unit();
    out["row"] = py::dict("subject"_a = name, "scan_vertices"_a = quality.scan_vertices, "scale"_a = quality.scale,
                          "rigid_residual"_a = quality.rigid_residual, "pose_inlier_share"_a = quality.pose_inlier_share,
                          "distance_mean"_a = quality.distance_mean, "distance_median"_a = quality.distance_median,
                          "distance_p95"_a = quality.distance_p95, "support_share"_a = quality.support_share,
                          "warnings"_a = joined_warnings(quality.warnings));
    py::list regions;
    for (const RegionReliability& g : quality.regions)
      regions.append(py::dict("region"_a = g.region, "vertices"_a = g.vertices, "support_share"_a = g.support_share,
                              "distance_median"_a = g.distance_median, "reliable"_a = g.reliable));
    out["regions"] = regions;
    out["scan"] = vertices_array(result.scan.V);  // the scan as given, moved into the model's frame
    return RegistrationResult{out};
  }

 private:
  static std::string joined_warnings(const std::vector<std::string>& warnings) {
    std::string text;
    for (const auto& w : warnings) text += (text.empty() ? "" : "; ") + w;
    return text;
  }

  const ShapeCoder& coder(CodeKind kind) {
    py::gil_scoped_release release;  // a first use loads the network
    return loaded_->coder(kind);
  }
  const ScreeningReference& screening(CodeKind kind) {
    auto it = screening_.find(kind);
    if (it == screening_.end()) it = screening_.emplace(kind, screening_reference(coder(kind), dir_)).first;
    return it->second;
  }
  const TrainedModel& network() {
    py::gil_scoped_release release;  // a first use loads it
    return *loaded_->network();
  }
  // The options parsed once per distinct set of keywords (the last kept): a loop of calls parses them once.
  const EncodeOptions& encode_options_for(const std::vector<std::string>& args) {
    if (!encode_options_ || encode_args_ != args) {
      encode_options_ = encode_options(parse_as("encode", encode_option_table(), args));
      encode_args_ = args;
    }
    return *encode_options_;
  }
  // One registrar per distinct set of options, the last one kept (a loop registers with the same options).
  const ScanRegistrar& registrar(const std::vector<std::string>& args) {
    if (!registrar_ || registrar_args_ != args) {
      RegisterOptions options = register_options(parse_as("register", register_option_table(), args));
      registrar_.reset();
      py::gil_scoped_release release;
      registrar_ = std::make_unique<ScanRegistrar>(options, *loaded_);
      registrar_args_ = args;
    }
    return *registrar_;
  }

  fs::path dir_;
  std::unique_ptr<LoadedModel> loaded_;  // loaded once; the network and the mu coder on first use
  const ShapeCoder* eigenprojections_ = nullptr;
  DistanceUnit unit_;
  std::map<CodeKind, ScreeningReference> screening_;
  std::optional<EncodeOptions> encode_options_;
  std::vector<std::string> encode_args_;
  std::unique_ptr<ScanRegistrar> registrar_;
  std::vector<std::string> registrar_args_;
};

// ---- module functions -----------------------------------------------------------------------------

py::tuple read_mesh_arrays(const std::string& path) {
  Mesh mesh = read_mesh(path);
  const py::ssize_t faces = mesh.F.rows();
  return py::make_tuple(vertices_array(std::move(mesh.V)), owned_array(std::move(mesh.F), {faces, 3}));
}

// A study with the command's options as keywords, run without the GIL and silently.
template <class Options, class Result>
Result run_study(const py::kwargs& kwargs, const std::string& study, po::options_description table,
                 Options (*to_options)(const po::variables_map&, const std::string&),
                 Result (*run)(const Options&)) {
  const std::vector<std::string> args = option_arguments(kwargs, {}, study);
  const Options options = to_options(parse_as("study " + study, std::move(table), args), "python: " + study + " " + joined(args));
  py::gil_scoped_release release;
  return run(options);
}

py::dict compare(const py::kwargs& kwargs) {
  const CompareResult result = run_study(kwargs, "compare", compare_option_table(), &compare_options, &run_compare);
  nlohmann::json summary = result.summary;
  py::dict out = json_to_python(summary);
  py::list regions;
  for (const CompareRegion& r : result.regions)
    regions.append(py::dict("region"_a = r.region, "latents"_a = r.latents, "test"_a = r.test, "statistic"_a = r.statistic,
                            "f"_a = r.f, "df1"_a = r.df1, "df2"_a = r.df2, "p"_a = r.p, "permutation_p"_a = r.permutation_p,
                            "q"_a = r.q, "permutation_q"_a = r.permutation_q,
                            "unreliable_registrations"_a = r.unreliable_registrations >= 0 ? py::object(py::int_(r.unreliable_registrations)) : py::object(py::none()),
                            "registration_unreliable"_a = r.registration_unreliable));
  out["results"] = regions;
  out["folder"] = result.folder.string();
  return out;
}

py::dict profile(const py::kwargs& kwargs) {
  const ProfileResult result = run_study(kwargs, "profile", profile_option_table(), &profile_options, &run_profile);
  nlohmann::json summary = result.summary;
  py::dict out = json_to_python(summary);
  py::dict z;
  for (const ProfileRegionResult& r : result.regions) z[py::str(r.region)] = vector_array(r.z);
  out["z"] = z;
  out["folder"] = result.folder.string();
  return out;
}

py::array_t<std::uint8_t> render(const py::object& vertices, const py::object& faces, const py::object& field, int width, int height,
                                 const std::string& camera, const std::string& colour_map, double max, const std::string& title,
                                 bool lighting) {
  Mesh mesh{vertices_from(vertices, "render: vertices"), faces_from(faces, "render: faces"), {}};
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= mesh.V.rows())
        throw InputError("render: faces: face " + std::to_string(f) + " refers to vertex " + std::to_string(mesh.F(f, k)) + ", not one of the " +
                         std::to_string(mesh.V.rows()) + " points");
  RenderOptions options;
  options.width = width;
  options.height = height;
  options.camera = parse_camera_preset(camera);
  options.lighting = lighting;
  if (!field.is_none()) {
    const auto values = numeric_array<double>(field, "render: field", {mesh.V.rows()}, "of shape (N,), one value per vertex");
    ScalarField f;
    f.values = Eigen::Map<const Eigen::VectorXd>(values.data(), mesh.V.rows());
    f.map = parse_colour_map(colour_map);
    f.max = max;
    f.title = title;
    options.field = f;
  }
  RgbImage image;
  {
    py::gil_scoped_release release;
    image = render_mesh_image(mesh, options);
  }
  using Bytes = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>;
  Bytes bytes = Eigen::Map<const Bytes>(image.rgb.data(), static_cast<Eigen::Index>(image.rgb.size()));
  return owned_array(std::move(bytes), {image.height, image.width, 3});
}

}  // namespace
}  // namespace ledvae

PYBIND11_MODULE(ledvae, m) {
  using namespace ledvae;
  m.doc() = "ledvae: local eigenprojection shape models of 3D meshes (register, encode, decode, generate, studies, render)";
  set_progress_enabled(false);  // silent by default; ledvae.set_progress(True) prints the command line's progress on stderr

  // The command line's error categories, with its exit codes: ledvae.Error (1) and its subclasses BadInput (3),
  // UsageError (2), Diverged (4). Kept for the life of the process (no destructor runs after the interpreter).
  static PyObject* error = PyErr_NewExceptionWithDoc("ledvae.Error", "an error of the ledvae engine; exit_code as the command line's",
                                                     PyExc_RuntimeError, nullptr);
  py::setattr(error, "exit_code", py::int_(1));
  m.attr("Error") = py::reinterpret_borrow<py::object>(error);
  const auto make = [&](const char* name, int code, const char* doc) {
    PyObject* cls = PyErr_NewExceptionWithDoc((std::string("ledvae.") + name).c_str(), doc, error, nullptr);
    py::setattr(cls, "exit_code", py::int_(code));
    m.attr(name) = py::reinterpret_borrow<py::object>(cls);
    return cls;
  };
  static PyObject* bad_input = make("BadInput", 3, "bad input data: the message names the file or array and what was expected");
  static PyObject* usage = make("UsageError", 2, "an option or argument that cannot be used");
  static PyObject* diverged = make("Diverged", 4, "a computation became non-finite");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(bad_input, e.what());
    } catch (const UsageError& e) {
      PyErr_SetString(usage, e.what());
    } catch (const DivergedError& e) {
      PyErr_SetString(diverged, e.what());
    }
  });

  m.def("set_progress", [](bool enabled) { set_progress_enabled(enabled); }, py::arg("enabled"),
        "print progress bars on stderr during long calls, as the command line does (off by default)");
  m.def("read_mesh", &read_mesh_arrays, py::arg("path"),
        "a mesh file (ply, obj, vtk, vtp) -> (V float64 (N, 3), F int32 (M, 3)), vertex order as stored");
  m.def("compare", &compare,
        "study compare with the command's options as keywords (codes=, subjects=, group=, out=, permutations=, ...); returns "
        "summary.json as a dict, with 'results' (the rows of results.csv) and 'folder'");
  m.def("profile", &profile,
        "study profile with the command's options as keywords (model=, reference=, scan=, out=, ...); returns summary.json as "
        "a dict, with 'z' (per region its latents' z-scores) and 'folder'");
  m.def("render", &render, py::arg("vertices"), py::arg("faces"), py::arg("field") = py::none(), py::arg("width") = 800,
        py::arg("height") = 800, py::arg("camera") = "three-quarter", py::arg("colour_map") = "sequential", py::arg("max") = 0.0,
        py::arg("title") = "", py::arg("lighting") = true,
        "an offscreen render (needs an X display, e.g. xvfb-run) -> uint8 (height, width, 3); a field colours the vertices");

  py::class_<RegistrationResult>(m, "Registration",
                                 "one registered scan: vertices, faces, supported, fit_distance, unit, row, regions, scan "
                                 "(attributes, or keys as in a dict)")
      .def("__getitem__", [](const RegistrationResult& r, const std::string& key) -> py::object {
        if (!r.parts.contains(key)) throw py::key_error(key);
        return r.parts[key.c_str()];
      })
      .def("__getattr__", [](const RegistrationResult& r, const std::string& key) -> py::object {
        if (!r.parts.contains(key)) throw py::attribute_error("Registration has no '" + key + "'");
        return r.parts[key.c_str()];
      })
      .def("__contains__", [](const RegistrationResult& r, const std::string& key) { return r.parts.contains(key); })
      .def("keys", [](const RegistrationResult& r) { return r.parts.attr("keys")(); })
      .def("as_dict", [](const RegistrationResult& r) { return py::dict(r.parts); })
      .def("__repr__", [](const RegistrationResult& r) {
        return "<ledvae.Registration " + std::string(py::str(r.parts["row"])) + ">";
      });

  py::class_<Model>(m, "Model", "a model directory (prepared, or trained), loaded once")
      .def(py::init<const std::string&, const std::string&, int>(), py::arg("path"), py::arg("device") = "cpu", py::arg("threads") = 0)
      .def_property_readonly("path", &Model::path)
      .def_property_readonly("regions", &Model::regions)
      .def_property_readonly("kappa", &Model::kappa)
      .def_property_readonly("latent_size", &Model::latent_size)
      .def_property_readonly("latent_names", &Model::latent_names, "the codes CSV's columns: <region>_<k>")
      .def_property_readonly("unit", &Model::unit, "'mm' when the model records its unit, else 'units'")
      .def_property_readonly("mm_per_unit", &Model::mm_per_unit)
      .def_property_readonly("trained", &Model::trained)
      .def_property_readonly("mean_shape", &Model::mean_shape)
      .def_property_readonly("faces", &Model::faces)
      .def("encode", &Model::encode, py::arg("vertices"),
           "meshes in template correspondence (N, 3) or (M, N, 3) -> codes (latent,) or (M, latent), with `ledvae encode`'s "
           "options as keywords (codes='eigenprojection'|'mu', align='model', with_sigma=, allow_outliers=)")
      .def("decode", &Model::decode, py::arg("codes"), "codes (latent,) or (M, latent) -> meshes (N, 3) or (M, N, 3); needs a trained model")
      .def("random_codes", &Model::random_codes_of, py::arg("n") = 16, py::arg("seed") = 1, py::arg("truncation") = 0.8,
           "the codes `ledvae generate --random n --seed --truncation` draws")
      .def("generate", &Model::generate, py::arg("n") = 16, py::arg("seed") = 1, py::arg("truncation") = 0.8,
           "the meshes `ledvae generate --random n` writes, (n, N, 3)")
      .def("register", &Model::register_scan, py::arg("vertices"), py::arg("faces"), py::arg("name") = "scan",
           "a raw scan (any topology) -> Registration: vertices (template correspondence, model frame), faces, supported, fit_distance "
           "(mm or units), row (its registration.csv columns), regions (regions.csv), scan (posed); `ledvae register`'s "
           "options as keywords (fit=, scale=, scan_mm_per_unit=, fit_regions=[...], features=, ...)");
}
