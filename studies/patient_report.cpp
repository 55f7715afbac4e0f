#include "studies/patient_report.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>
#include <sstream>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/hash.h"
#include "analysis/core/version.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "studies/change_study.h"
#include "studies/profile_study.h"
#include "studies/report.h"
#include "studies/study_output.h"
#include "viz/colour_maps.h"

extern char** environ;

namespace ledvae {

namespace fs = std::filesystem;

#ifndef LEDVAE_THREEJS_DIR
#define LEDVAE_THREEJS_DIR "/usr/share/javascript/three"
#endif

fs::path default_three_js_folder() { return LEDVAE_THREEJS_DIR; }

namespace {

std::string fixed(double v, int decimals) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::string percentile_text(double p) {
  if (p >= 99.95) return "above the 99.9th";
  if (p >= 99) return fixed(p, 1) + "th";
  return fixed(std::floor(p), 0) + "th";
}

std::string readable(const std::string& name) {
  std::string out = name;
  std::replace(out.begin(), out.end(), '_', ' ');
  return html_escape(out);
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + readable(names[i]);
  return out;
}

template <class Summary>
Summary read_summary_of(const fs::path& folder, StudyKind kind) {
  const nlohmann::json j = read_study_summary(folder);
  try {
    const StudyHeader header = j.get<StudyHeader>();
    if (header.study != kind)
      throw InputError((folder / "summary.json").string() + ": a " + study_kind_name(header.study) + " study; expected the results of `study " +
                       study_kind_name(kind) + "`");
    return j.get<Summary>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError((folder / "summary.json").string() + ": not a summary this program wrote (" + e.what() + ")");
  }
}

// One column of a study's displacement.csv, checked against the mesh's vertex count.
Eigen::VectorXd displacement_column(const fs::path& folder, const std::string& column, Eigen::Index vertices) {
  const CsvTable table = read_csv(folder / "displacement.csv");
  const int c = table.column(column);
  if (static_cast<Eigen::Index>(table.rows.size()) != vertices)
    throw InputError(table.file + ": " + std::to_string(table.rows.size()) + " vertices; the profile's mesh has " + std::to_string(vertices) +
                     " (the two studies are of different models)");
  Eigen::VectorXd v(vertices);
  for (Eigen::Index i = 0; i < vertices; ++i) {
    const std::string& cell = table.rows[static_cast<size_t>(i)][static_cast<size_t>(c)];
    char* end = nullptr;
    v[i] = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || !std::isfinite(v[i]))
      throw InputError(table.file + ", line " + std::to_string(table.line_numbers[static_cast<size_t>(i)]) + ": " + column + " '" + cell +
                       "' is not a number");
  }
  return v;
}

// A colour scale's end: the 95th percentile of |values| rounded up to a round number (1, 1.5, 2, 3, 4, 5, 6
// or 8 times a power of ten), so that a few wild vertices (holes, the scan's edge) do not wash out the rest.
double scale_end(const Eigen::VectorXd& values) {
  std::vector<double> a(static_cast<size_t>(values.size()));
  for (Eigen::Index i = 0; i < values.size(); ++i) a[static_cast<size_t>(i)] = std::fabs(values[i]);
  const size_t k = std::min(a.size() - 1, static_cast<size_t>(0.95 * static_cast<double>(a.size())));
  std::nth_element(a.begin(), a.begin() + static_cast<long>(k), a.end());
  const double top = std::max(a[k], 1e-9), power = std::pow(10.0, std::floor(std::log10(top)));
  for (const double step : {1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0})
    if (step * power >= top) return step * power;
  return 10 * power;
}

struct ViewField {
  std::string name, label;  // button id and its text
  Eigen::VectorXd values;   // per vertex, in the unit
  double end = 1;           // the colour scale is -end .. +end
};

std::string base64_of(const void* data, size_t bytes) { return base64_encode(std::string(static_cast<const char*>(data), bytes)); }

std::string gradient_css() {
  std::string stops;
  for (int i = 0; i <= 4; ++i) {
    const Rgb c = map_colour(ColourMap::Diverging, i / 4.0);
    stops += (i ? "," : "") + std::string("rgb(") + std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]) + ")";
  }
  return "linear-gradient(to right," + stops + ")";
}

// The mesh and its fields' colours for the viewer, as JSON of base64 arrays (float32 positions, uint32
// faces, RGB bytes per field).
std::string view_data_json(const Mesh& mesh, const std::vector<ViewField>& fields, const std::string& unit) {
  std::vector<float> positions(static_cast<size_t>(mesh.V.size()));
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) positions[static_cast<size_t>(3 * i + k)] = static_cast<float>(mesh.V(i, k));
  std::vector<std::uint32_t> indices(static_cast<size_t>(mesh.F.size()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) indices[static_cast<size_t>(3 * f + k)] = static_cast<std::uint32_t>(mesh.F(f, k));
  nlohmann::json j;
  j["positions"] = base64_of(positions.data(), positions.size() * sizeof(float));
  j["indices"] = base64_of(indices.data(), indices.size() * sizeof(std::uint32_t));
  j["unit"] = unit;
  for (const ViewField& f : fields) {
    std::string rgb;
    for (Eigen::Index i = 0; i < f.values.size(); ++i) {
      const Rgb c = map_colour(ColourMap::Diverging, 0.5 + f.values[i] / (2 * f.end));
      rgb.append(reinterpret_cast<const char*>(c.data()), 3);
    }
    j["fields"].push_back({{"name", f.name}, {"label", f.label}, {"end", f.end}, {"colours", base64_encode(rgb)}});
  }
  return j.dump();
}

// x of a percentile on the chart's tail scale: log10(1 / (1 - p)), so that 90, 99 and 99.9 are equally spaced.
double tail_position(double percentile) {
  const double q = std::clamp(1 - percentile / 100, std::pow(10.0, -3.5), 1.0);
  return -std::log10(q) / 3.5;
}

std::string percentile_chart_svg(const ProfileSummary& s) {
  const int label_width = 130, track = 330, row = 24, top = 8;
  const int height = top + row * static_cast<int>(s.regions.size()) + 34;
  std::ostringstream svg;
  svg << "<svg class=\"chart\" viewBox=\"0 0 " << label_width + track + 20 << " " << height << "\" width=\"" << label_width + track + 20
      << "\" height=\"" << height << "\" role=\"img\" aria-label=\"percentile of each region against the norm\">\n";
  const auto x = [&](double p) { return label_width + track * tail_position(p); };
  const double bottom = top + row * static_cast<double>(s.regions.size());
  svg << "<rect x=\"" << x(0) << "\" y=\"" << top << "\" width=\"" << x(95) - x(0) << "\" height=\"" << bottom - top << "\" fill=\"#e4f2e2\"/>"
      << "<rect x=\"" << x(95) << "\" y=\"" << top << "\" width=\"" << x(99) - x(95) << "\" height=\"" << bottom - top << "\" fill=\"#fcebc9\"/>"
      << "<rect x=\"" << x(99) << "\" y=\"" << top << "\" width=\"" << label_width + track - x(99) << "\" height=\"" << bottom - top
      << "\" fill=\"#f7d2cd\"/>\n";
  for (const auto& [p, text] : std::vector<std::pair<double, const char*>>{{50, "50th"}, {90, "90th"}, {95, "95th"}, {99, "99th"}, {99.9, "99.9th"}})
    svg << "<line x1=\"" << x(p) << "\" x2=\"" << x(p) << "\" y1=\"" << top << "\" y2=\"" << bottom + 4 << "\" stroke=\"#999\" stroke-width=\"0.6\"/>"
        << "<text x=\"" << x(p) << "\" y=\"" << bottom + 16 << "\" text-anchor=\"middle\" font-size=\"10\">" << text << "</text>\n";
  svg << "<text x=\"" << label_width + track / 2 << "\" y=\"" << bottom + 30
      << "\" text-anchor=\"middle\" font-size=\"10\" fill=\"#555\">percentile among typical people (farther from the norm to the right)</text>\n";
  for (size_t r = 0; r < s.regions.size(); ++r) {
    const ProfileRegion& g = s.regions[r];
    const double y = top + row * (static_cast<double>(r) + 0.5);
    const bool unreliable = g.registration == "unreliable";
    const std::string colour = unreliable ? "#999" : g.deviates ? "#c0392b" : g.percentile > 95 ? "#d68910" : "#2e7d32";
    svg << "<text x=\"" << label_width - 8 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\" font-size=\"12\""
        << (g.deviates ? " font-weight=\"bold\"" : "") << ">" << readable(g.region) << "</text>"
        << "<line x1=\"" << x(0) << "\" x2=\"" << x(g.percentile) << "\" y1=\"" << y << "\" y2=\"" << y << "\" stroke=\"" << colour
        << "\" stroke-width=\"3\" opacity=\"0.5\"/>"
        << "<circle cx=\"" << x(g.percentile) << "\" cy=\"" << y << "\" r=\"6\" " << (unreliable ? "fill=\"white\" stroke=\"#999\" stroke-width=\"2\"" : "fill=\"" + colour + "\"")
        << "><title>" << readable(g.region) << ": " << percentile_text(g.percentile) << " percentile"
        << (unreliable ? ", registration not vouched for" : "") << "</title></circle>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::string headline_html(const ProfileSummary& s) {
  std::string h, caution;
  // A scan the screening calls an outlier (profiled with --allow-outliers) is said first: what follows may be the scan's fault.
  if (s.screening.rfind("outlier", 0) == 0)
    caution = "<span class=\"warn\">This scan lies outside what the model was built from (" + html_escape(s.screening) +
        "); read what follows with care.</span> ";
  if (s.deviating.empty())
    h = "No region of the face differs from the norm";
  else
    h = "<strong>" + joined(s.deviating) + "</strong> " + (s.deviating.size() == 1 ? "differs" : "differ") + " from the norm";
  h += s.age ? " for this age" : "";
  if (!s.deviating.empty()) {
    std::vector<std::string> parts;
    for (const ProfileRegion& r : s.regions)
      if (r.deviates) parts.push_back(readable(r.region) + ": " + percentile_text(r.percentile) + " percentile");
    std::string list;
    for (const std::string& p : parts) list += (list.empty() ? "" : "; ") + p;
    h += " (" + list + ")";
  }
  return caution + h + ".";
}

std::string registration_html(const ProfileSummary& s) {
  std::string h;
  if (s.registration_fit) {
    const RegistrationFit& f = *s.registration_fit;
    h = "The template was fitted to the scan to within " + fixed(f.distance_median, 2) + " " + html_escape(f.unit) + " (median; 95 % of points within " +
        fixed(f.distance_p95, 2) + " " + html_escape(f.unit) + "), with " + fixed(100 * f.support_share, 0) + " % of the face covered by the scan. ";
    for (const std::string& w : f.warnings) h += "<span class=\"warn\">" + html_escape(w) + "</span> ";
  } else {
    h = "The scan was given already in the model's correspondence; its registration was not measured here. ";
  }
  bool measured = false;
  for (const ProfileRegion& r : s.regions) measured = measured || !r.registration.empty();
  if (!s.unreliable_registration.empty())
    h += "The registration <strong>cannot vouch for " + joined(s.unreliable_registration) +
         "</strong> (too little of the scan there, or the fit too far from it): " + (s.unreliable_registration.size() == 1 ? "it is" : "they are") +
         " drawn hollow in the chart and never called different.";
  else if (measured)
    h += "Every region was covered well enough to be trusted.";
  if (s.screening != "ok") h += " <span class=\"warn\">Screening: " + html_escape(s.screening) + "</span>";
  return h;
}

std::string change_html(const ChangeSummary& c) {
  std::string h = "<h2>Change since the earlier scan</h2><p>";
  if (c.changed.empty())
    h += "No region changed by more than scanning the same face twice explains.";
  else {
    h += "<strong>" + joined(c.changed) + "</strong> changed by more than scanning the same face twice explains (";
    std::string list;
    for (const ChangeRegion& r : c.regions)
      if (r.changed) list += (list.empty() ? "" : "; ") + readable(r.region) + ": up to " + fixed(r.displacement_max, 1) + " " + html_escape(c.unit);
    h += list + ").";
  }
  h += " The largest movement of any point is " + fixed(c.max_displacement, 1) + " " + html_escape(c.unit) +
       "; the 3D view shows the change when you choose <em>change since the earlier scan</em>.";
  if (!c.unreliable_registration.empty())
    h += " One of the two registrations cannot vouch for " + joined(c.unreliable_registration) + ", which is therefore never called changed.";
  return h + "</p>\n";
}

std::string method_html(const ProfileSummary& s, const ChangeSummary* c) {
  std::ostringstream h;
  h << "<h2>How this was measured, and its limits</h2>\n<p>The scan was fitted with the model's template surface so that every point of "
       "the face has its counterpart on every other face. Each region of the face was then summarised by a few numbers of the shape model, and "
       "those numbers were compared with "
    << (s.age ? "what is typical at age " + fixed(*s.age, 2) + " in a normative model of " + std::to_string(s.reference_n) +
                    " reference people (means and spread that change smoothly with age)"
              : "those of " + std::to_string(s.reference_n) + " reference people" + (s.match.empty() ? "" : " (" + html_escape(s.match) + ")"))
    << ". A region's percentile says how unusual it is: at the 95th percentile, 1 in 20 typical people are as far from the norm or farther. "
       "A region is called different only when it stays unusual after allowing for the number of regions looked at (Holm's correction; "
       "a typical person has at most a 5 % chance of any region being called different).</p>\n"
       "<p>The colours show where the surface lies outside (red) or inside (blue) the typical face, in "
    << html_escape(s.unit) << "; differences smaller than the registration's error are noise. ";
  if (c)
    h << "The change since the earlier scan is judged against the differences seen when " << c->retest_n
      << " people were scanned twice with no real change between, so that scanner and registration noise are measured, not assumed. ";
  h << "</p>\n<p>Limits: the comparison assumes that the reference people are like this patient in what the model does not adjust for "
       "(population, scanner, expression). A region the registration cannot vouch for may show the fit's error rather than the anatomy. "
       "This page is a measurement aid for a clinician, not a diagnosis.</p>\n";
  return h.str();
}

// three.js r111 (global THREE) and its OrbitControls, inlined.
std::string three_js_source(const fs::path& folder) {
  const fs::path three = folder / "build" / "three.min.js", orbit = folder / "examples" / "js" / "controls" / "OrbitControls.js";
  for (const fs::path& file : {three, orbit})
    if (!fs::exists(file))
      throw InputError(file.string() + ": not found; the patient report's 3D view inlines three.js (Debian package libjs-three: "
                       "`apt-get install libjs-three`, which ./setup.sh does)");
  return read_file_bytes(three) + "\n" + read_file_bytes(orbit) + "\n";
}

constexpr const char* kViewerScript = R"JS(
(function () {
  var data = JSON.parse(document.getElementById('view-data').textContent);
  function bytes(b64) { var s = atob(b64), a = new Uint8Array(s.length); for (var i = 0; i < s.length; ++i) a[i] = s.charCodeAt(i); return a; }
  var holder = document.getElementById('view-holder'), canvas = document.getElementById('view');
  var renderer;
  try { renderer = new THREE.WebGLRenderer({canvas: canvas, antialias: true, preserveDrawingBuffer: true}); }
  catch (e) { holder.classList.add('no-webgl'); return; }
  var geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bytes(data.positions).buffer), 3));
  geometry.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(data.indices).buffer), 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  var colours = data.fields.map(function (f) {
    var b = bytes(f.colours), c = new Float32Array(b.length);
    for (var i = 0; i < b.length; ++i) c[i] = b[i] / 255;
    return new THREE.BufferAttribute(c, 3);
  });
  geometry.setAttribute('color', colours[0]);
  var mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({vertexColors: THREE.VertexColors, side: THREE.DoubleSide}));
  var centre = geometry.boundingSphere.center, radius = geometry.boundingSphere.radius;
  mesh.position.set(-centre.x, -centre.y, -centre.z);
  var pivot = new THREE.Group();
  pivot.add(mesh);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  scene.add(pivot);
  var camera = new THREE.PerspectiveCamera(30, canvas.clientWidth / canvas.clientHeight, radius / 100, radius * 100);
  camera.position.set(0, 0, radius * 3.6);
  camera.add(new THREE.DirectionalLight(0xffffff, 0.55));
  scene.add(camera);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x777777, 0.75));
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  var turn = /turn=(-?[0-9.]+)/.exec(location.hash);  // report.html#turn=90: the view turned by 90 degrees about the vertical
  pivot.rotation.y = turn ? parseFloat(turn[1]) * Math.PI / 180 : 0;
  function draw() { renderer.render(scene, camera); }
  var controls = new THREE.OrbitControls(camera, canvas);
  controls.addEventListener('change', draw);
  function show(k) {
    geometry.setAttribute('color', colours[k]);
    document.getElementById('legend-low').textContent = '-' + data.fields[k].end + ' ' + data.unit;
    document.getElementById('legend-high').textContent = '+' + data.fields[k].end + ' ' + data.unit;
    document.getElementById('legend-title').textContent = data.fields[k].label;
    document.querySelectorAll('.field').forEach(function (b, i) { b.classList.toggle('on', i === k); });
    draw();
  }
  document.querySelectorAll('.field').forEach(function (b, i) { b.addEventListener('click', function () { show(i); }); });
  show(0);
  document.body.setAttribute('data-view', 'drawn');
})();
)JS";

constexpr const char* kStyle =
    "body{font-family:'DejaVu Sans',Arial,sans-serif;max-width:1000px;margin:1.2em auto;color:#1d1d1d;line-height:1.4;font-size:14px}"
    "h1{font-size:1.5em;margin:.1em 0}h2{font-size:1.1em;margin:1em 0 .3em;border-bottom:1px solid #ccc}"
    ".sub{color:#555}.verdict{font-size:1.2em;margin:.6em 0}.warn{color:#a04000}"
    ".row{display:flex;gap:20px;align-items:flex-start;flex-wrap:wrap}"
    "#view-holder{width:440px}#view{width:440px;height:400px;border:1px solid #ddd;display:block;cursor:grab}"
    "#view-holder.no-webgl #view{display:none}.fallback{display:none}#view-holder.no-webgl .fallback{display:block}"
    ".legend{display:flex;align-items:center;gap:6px;font-size:12px;margin-top:4px}.bar{flex:1;height:10px;border:1px solid #aaa}"
    ".field{font-size:12px;margin:4px 4px 0 0;padding:2px 8px;border:1px solid #888;background:#f4f4f4;border-radius:3px}"
    ".field.on{background:#333;color:#fff}.hint{font-size:11px;color:#666}"
    "img.growth{max-width:100%;border:1px solid #eee}footer{font-size:10px;color:#666;margin-top:1em}"
    "@page{size:A4;margin:11mm}@media print{body{margin:0;max-width:none;font-size:11px}.field,.hint{display:none}"
    "#view-holder,#view{width:350px}#view{height:318px}svg.chart{width:330px;height:auto}img.growth{max-height:230px}}";

std::string png_figure(const fs::path& file, const std::string& alt, const std::string& css_class) {
  return "<img class=\"" + css_class + "\" alt=\"" + html_escape(alt) + "\" src=\"data:image/png;base64," + base64_encode(read_file_bytes(file)) + "\">";
}

std::string page_html(const PatientReportOptions& o, const ProfileSummary& s, const ChangeSummary* change, const std::string& view_json,
                      const std::vector<ViewField>& fields, const std::string& three) {
  const std::string title = o.title.empty() ? "Head shape report: " + s.subject : o.title;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(title) << "</title>\n<style>" << kStyle
    << "</style></head><body>\n<h1>" << html_escape(title) << "</h1>\n<div class=\"sub\">" << html_escape(s.subject)
    << (s.age ? " · age " + fixed(*s.age, 2) : "") << " · scan " << html_escape(fs::path(s.scan).filename().string()) << "</div>\n"
    << "<p class=\"verdict\">" << headline_html(s) << "</p>\n<div class=\"row\">\n<div id=\"view-holder\"><canvas id=\"view\"></canvas>"
    << "<div class=\"fallback\">This browser has no WebGL; the 3D view cannot be shown.</div>\n";
  for (size_t k = 0; k < fields.size(); ++k) h << "<button class=\"field\" type=\"button\">" << html_escape(fields[k].label) << "</button>";
  h << "\n<div class=\"legend\"><span id=\"legend-low\"></span><span class=\"bar\" style=\"background:" << gradient_css()
    << "\"></span><span id=\"legend-high\"></span></div><div class=\"legend\"><span id=\"legend-title\"></span></div>"
    << "<div class=\"hint\">Drag to turn the face, scroll to zoom; blue: inside the typical surface, red: outside.</div></div>\n"
    << "<div><h2 style=\"margin-top:0\">Each region against the norm" << (s.age ? " for age " + fixed(*s.age, 2) : "") << "</h2>\n"
    << percentile_chart_svg(s) << "</div>\n</div>\n<h2>Can the scan be trusted?</h2><p>" << registration_html(s) << "</p>\n";
  if (change) h << change_html(*change);
  if (fs::exists(o.profile / "growth_charts.png"))
    h << "<h2>Growth charts</h2><p>Per region, the typical value over age (solid) with the range of 95 % of typical people (dashed), and this "
         "patient (dot).</p>"
      << png_figure(o.profile / "growth_charts.png", "growth charts", "growth") << "\n";
  h << method_html(s, change) << "<footer>Written by ledvae " << kLedvaeVersion << " from " << html_escape(fs::absolute(o.profile).string())
    << (change ? " and " + html_escape(fs::absolute(o.change).string()) : "") << "; model " << html_escape(s.model) << ".</footer>\n"
    << "<script id=\"view-data\" type=\"application/json\">" << view_json << "</script>\n<script>" << three << "</script>\n<script>"
    << kViewerScript << "</script>\n</body></html>\n";
  return h.str();
}

}  // namespace

void write_patient_report(const PatientReportOptions& o) {
  const ProfileSummary s = read_summary_of<ProfileSummary>(o.profile, StudyKind::Profile);
  const Mesh mesh = read_mesh(o.profile / "displacement.ply");
  std::vector<ViewField> fields;
  fields.push_back({"deviation", "deviation from the norm (" + s.unit + ")", displacement_column(o.profile, "scan_vs_reference_mean", mesh.V.rows()), 1});
  std::optional<ChangeSummary> change;
  if (!o.change.empty()) {
    change = read_summary_of<ChangeSummary>(o.change, StudyKind::Change);
    if (change->unit != s.unit)
      throw InputError((o.change / "summary.json").string() + ": lengths in " + change->unit + "; the profile's are in " + s.unit);
    fields.push_back({"change", "change since the earlier scan (" + s.unit + ")", displacement_column(o.change, "change_along_normal", mesh.V.rows()), 1});
  }
  for (ViewField& f : fields) f.end = scale_end(f.values);
  const std::string three = three_js_source(o.three_js.empty() ? default_three_js_folder() : o.three_js);
  const std::string html = page_html(o, s, change ? &*change : nullptr, view_data_json(mesh, fields, s.unit), fields, three);
  write_file_atomically(o.out, [&](std::ostream& f) { f << html; });
  if (!o.pdf.empty()) print_to_pdf(o.out, o.pdf, o.chromium);
}

int print_to_pdf(const fs::path& html, const fs::path& pdf, const std::string& chromium) {
  const fs::path absolute_pdf = fs::absolute(pdf);
  const fs::path temporary = absolute_pdf.parent_path() / ("." + absolute_pdf.filename().string() + ".printing");
  const fs::path log = absolute_pdf.parent_path() / ("." + absolute_pdf.filename().string() + ".chromium.log");
  std::vector<std::string> args = {chromium, "--headless", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
                                   "--enable-unsafe-swiftshader", "--virtual-time-budget=8000", "--no-pdf-header-footer",
                                   "--print-to-pdf=" + temporary.string(), "file://" + fs::absolute(html).string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int failed = posix_spawnp(&pid, chromium.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  if (failed == 0) waitpid(pid, &status, 0);
  const bool ok = failed == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::exists(temporary) && fs::file_size(temporary) > 0;
  if (!ok) {
    const std::string output = fs::exists(log) ? read_file_bytes(log) : "";
    std::error_code ignored;
    fs::remove(temporary, ignored);
    fs::remove(log, ignored);
    throw InputError(pdf.string() + ": Chromium ('" + chromium + "') could not print " + html.string() +
                     (failed ? " (it cannot be started; install chromium or give --chromium)" : "") +
                     (output.empty() ? "" : ": " + output.substr(output.size() > 600 ? output.size() - 600 : 0)));
  }
  std::error_code ignored;
  fs::remove(log, ignored);
  const std::string bytes = read_file_bytes(temporary);
  fs::rename(temporary, absolute_pdf);
  const std::regex page(R"(/Type\s*/Page[^s])");
  return static_cast<int>(std::distance(std::sregex_iterator(bytes.begin(), bytes.end(), page), std::sregex_iterator()));
}

}  // namespace ledvae
