#include "studies/edit.h"

#include <iostream>

#include "analysis/codes.h"
#include "analysis/errors.h"
#include "encoder/runtime.h"
#include "studies/options.h"
#include "viz/display.h"

namespace ledvae {

namespace fs = std::filesystem;

EditableModel editable_model(const TrainedModel& model) {
  EditableModel e;
  e.template_mesh = model.template_mesh();
  e.region_names = model.region_names();
  e.region_vertices = model.region_vertices();
  e.kappa = model.kappa();
  e.generate = [&model](const Eigen::VectorXd& z) { return model.generate(z.transpose()).front(); };
  return e;
}

int edit_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("codes", po::value<std::string>()->default_value(""), "start from a subject's code in this codes CSV (ledvae encode)")
      ("subject", po::value<std::string>()->default_value(""), "the subject of --codes (default: its only row)")
      ("truncation", po::value<double>()->default_value(0.8, "0.8"), "standard deviation of the random codes (key r)")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the random codes")
      ("range", po::value<double>()->default_value(3.0), "the latent sliders span -range..range")
      ("save-to", po::value<std::string>()->default_value("."), "folder for saved meshes (key s) and screenshots (key p)")
      ("width", po::value<int>()->default_value(1100), "window width in pixels")
      ("height", po::value<int>()->default_value(800), "window height in pixels")
      ("threads", po::value<int>()->default_value(0), "LibTorch threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("edit", "--model MODEL_DIR [--codes codes.csv --subject ID]",
                     "An interactive window with the generated head: pick a region (slider, or keys n / b) and move its\n"
                     "kappa latents with the sliders. Keys: r random code, 0 back to the start, h heat map of the\n"
                     "distance from the starting shape, s save the mesh as PLY, p save a screenshot, q quit. Starts\n"
                     "from the zero code, or from a subject's code. Needs an X display.",
                     o, args, vm))
    return 0;
  require_display();
  EditorOptions options;
  options.width = vm["width"].as<int>();
  options.height = vm["height"].as<int>();
  if (options.width < 320 || options.height < 240 || options.width > 8192 || options.height > 8192)
    throw UsageError("--width must be 320..8192 and --height 240..8192");
  options.truncation = vm["truncation"].as<double>();
  options.slider_range = vm["range"].as<double>();
  if (!(options.truncation > 0) || !(options.slider_range > 0)) throw UsageError("--truncation and --range must be positive");
  options.seed = vm["seed"].as<std::uint64_t>();
  options.save_folder = vm["save-to"].as<std::string>();
  if (!fs::is_directory(options.save_folder)) throw UsageError("--save-to " + options.save_folder.string() + ": not a folder");
  configure_torch({vm["device"].as<std::string>(), threads_option(vm)});
  const auto model = TrainedModel::load(vm["model"].as<std::string>(), vm["device"].as<std::string>());
  Eigen::VectorXd start = Eigen::VectorXd::Zero(model->latent_size());
  const std::string codes_file = vm["codes"].as<std::string>(), subject = vm["subject"].as<std::string>();
  if (!codes_file.empty()) {
    const Codes codes = read_codes_csv(codes_file, model->region_names(), model->kappa());
    size_t row = codes.subjects.size();
    if (subject.empty()) {
      if (codes.subjects.size() != 1)
        throw UsageError(codes_file + " has " + std::to_string(codes.subjects.size()) + " subjects: choose one with --subject");
      row = 0;
    } else {
      for (size_t r = 0; r < codes.subjects.size(); ++r)
        if (codes.subjects[r] == subject) row = r;
      if (row == codes.subjects.size()) throw InputError(codes_file + ": no subject '" + subject + "'");
    }
    start = codes.mu.row(static_cast<Eigen::Index>(row)).transpose();
  } else if (!subject.empty()) {
    throw UsageError("--subject needs --codes");
  }
  LatentEditor editor(editable_model(*model), start, options);
  editor.run();
  return 0;
}

}  // namespace ledvae
