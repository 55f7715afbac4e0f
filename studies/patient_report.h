// `ledvae report --patient`: one page for a clinician, from a `study profile` results folder (and
// optionally a `study change` one): the registered face coloured by its deviation from the norm in mm in
// a 3D view that turns in the browser (three.js, inlined, so the file opens offline), per region the
// percentile against the norm as a chart, what the registration can vouch for, the change since the last
// scan, and the method and its limits in plain words. Printable to PDF (Chromium's print-to-PDF).
#pragma once
#include <filesystem>
#include <string>

namespace ledvae {

struct PatientReportOptions {
  std::filesystem::path profile;  // `study profile` results folder
  std::filesystem::path change;   // optional `study change` results folder of the same subject
  std::filesystem::path out = "patient_report.html";
  std::filesystem::path pdf;      // optional: also printed to this PDF by headless Chromium
  std::string title;              // default: "Head shape report: <subject>"
  // three.min.js and examples/js/controls/OrbitControls.js (Debian's libjs-three; setup.sh installs it).
  std::filesystem::path three_js;
  std::string chromium = "chromium";
};

// The folder the build found three.js in (CMake LEDVAE_THREEJS_DIR).
std::filesystem::path default_three_js_folder();

// InputError for folders that are not a profile (or a change) this program wrote, a change of another
// mesh, or a missing three.js; nothing is written then. The HTML (and PDF) are written atomically.
void write_patient_report(const PatientReportOptions& options);

// Prints `html` to `pdf` with headless Chromium (A4, no header or footer; WebGL by SwiftShader); the
// number of pages. InputError when Chromium cannot be run or writes nothing.
int print_to_pdf(const std::filesystem::path& html, const std::filesystem::path& pdf, const std::string& chromium);

}  // namespace ledvae
