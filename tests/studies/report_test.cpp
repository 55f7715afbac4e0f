// `ledvae report`: well-formed, self-contained HTML whose embedded images decode.
#include "studies/report.h"

#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkPNGWriter.h>
#include <vtkSmartPointer.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <set>

#include "analysis/core/files.h"
#include "analysis/core/random.h"
#include "studies/study_output.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

using testing::run_ledvae;
using testing::ScratchDir;

std::string base64_decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  // Only the last 14 bits matter; an int accumulator overflowed on long payloads (UBSan: signed left shift).
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const int v = value(c);
    if (v < 0) ADD_FAILURE() << "not base64: " << c;
    buffer = ((buffer << 6) | static_cast<unsigned>(v)) & 0xffffu;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  return out;
}

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Balanced tags, nothing from the network.
void expect_well_formed_and_offline(const std::string& html) {
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  for (const std::string tag : {"table", "section", "figure", "ul", "thead", "tbody", "caption", "figcaption", "h1", "h2", "p"})
    EXPECT_EQ(count(html, "<" + tag + ">") + count(html, "<" + tag + " "), count(html, "</" + tag + ">")) << tag;
  EXPECT_EQ(html.find("http://"), std::string::npos);  // nothing fetched from the network
  EXPECT_EQ(html.find("https://"), std::string::npos);
}

struct EmbeddedImage {
  std::string name, png;  // the alt text (file name) and the decoded bytes
};
std::vector<EmbeddedImage> embedded_images(const std::string& html) {
  const std::string marker = "src=\"data:image/png;base64,";
  std::vector<EmbeddedImage> images;
  for (size_t at = html.find("<img alt=\""); at != std::string::npos; at = html.find("<img alt=\"", at + 1)) {
    const size_t name_begin = at + 10, name_end = html.find('"', name_begin);
    const size_t begin = html.find(marker, at) + marker.size(), end = html.find('"', begin);
    images.push_back({html.substr(name_begin, name_end - name_begin), base64_decode(html.substr(begin, end - begin))});
  }
  return images;
}

std::array<int, 2> png_size(const std::filesystem::path& file) {
  const testing::PngImage image = testing::read_png(file);
  return {image.width, image.height};
}

// Every study's name is one table (StudyKind); a summary naming no study of this program is refused naming the file.
TEST(Report, AStudyNameNoStudyWritesIsRefusedNamingTheSummary) {
  for (StudyKind k : {StudyKind::Eigenprojections, StudyKind::Normality, StudyKind::Locality, StudyKind::SignedDistance, StudyKind::Compare,
                      StudyKind::Associate, StudyKind::Profile, StudyKind::Traversals, StudyKind::Interpolate, StudyKind::Swap,
                      StudyKind::Manipulate, StudyKind::Normative, StudyKind::Change})
    EXPECT_EQ(parse_study_kind(study_kind_name(k)), k) << study_kind_name(k);
  EXPECT_STREQ(study_kind_name(StudyKind::SignedDistance), "signed-distance");
  ScratchDir dir;
  std::filesystem::create_directories(dir / "odd");
  testing::write_text(dir / "odd" / "summary.json", R"({"study": "horoscope", "program": "ledvae", "command_line": ""})");
  const std::string message = testing::input_error_of([&] { write_report({dir / "odd"}, dir / "report.html", "t", 10); });
  EXPECT_NE(message.find("summary.json: not a summary this program wrote"), std::string::npos) << message;
  EXPECT_NE(message.find("study 'horoscope'"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(dir / "report.html"));
}

TEST(Report, HtmlEscape) {
  EXPECT_EQ(html_escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
}

TEST(Report, SelfContainedHtmlWithDecodableImages) {
  ScratchDir dir;
  {
    std::ofstream codes(dir / "codes.csv"), subjects(dir / "subjects.csv");
    codes << "subject,nose_1,nose_2,jaw_1,jaw_2\n";
    subjects << "subject,group\n";
    Rng rng(4);
    for (int s = 0; s < 40; ++s) {
      codes << 's' << s;
      for (int c = 0; c < 4; ++c) codes << ',' << rng.normal() + (s < 20 && c == 0 ? 1.5 : 0.0);
      codes << '\n';
      subjects << 's' << s << ',' << (s < 20 ? "case" : "control") << '\n';
    }
  }
  ASSERT_EQ(run_ledvae("study compare --codes " + (dir / "codes.csv").string() + " --subjects " + (dir / "subjects.csv").string() +
                       " --group group --permutations 99 --out " + (dir / "cmp").string()).exit_code, 0);
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(37, 23, 1);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) {
      auto* p = static_cast<unsigned char*>(image->GetScalarPointer(x, y, 0));
      p[0] = static_cast<unsigned char>(7 * x);
      p[1] = static_cast<unsigned char>(11 * y);
      p[2] = 128;
    }
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetFileName((dir / "cmp" / "figure.png").c_str());
  writer->SetInputData(image);
  writer->Write();
  const auto r = run_ledvae("report --results " + (dir / "cmp").string() + " --out " + (dir / "report.html").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = read_file_bytes(dir / "report.html");
  expect_well_formed_and_offline(html);
  EXPECT_NE(html.find("Headline numbers"), std::string::npos);
  EXPECT_NE(html.find("nose"), std::string::npos);
  EXPECT_NE(html.find("Provenance"), std::string::npos);
  // Every embedded image is the exact bytes of a PNG of the folder (compare adds its own chart when a
  // display is available); figure.png decodes to its size.
  size_t images = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "cmp")) images += entry.path().extension() == ".png";
  const std::vector<EmbeddedImage> embedded = embedded_images(html);
  ASSERT_EQ(count(html, "src=\"data:image/png;base64,"), images);
  ASSERT_EQ(embedded.size(), images);
  bool found_figure = false;
  for (const EmbeddedImage& e : embedded) {
    EXPECT_EQ(e.png, read_file_bytes(dir / "cmp" / e.name)) << e.name;
    if (e.name != "figure.png") continue;
    found_figure = true;
    testing::write_text(dir / "decoded.png", e.png);
    EXPECT_EQ(png_size(dir / "decoded.png"), (std::array<int, 2>{37, 23}));
  }
  EXPECT_TRUE(found_figure);
  EXPECT_EQ(run_ledvae("report --results " + dir.path().string() + " --out " + (dir / "bad.html").string()).exit_code, 3);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.html"));
}

// The real demo (phantom -> ... -> report.html, a few minutes): its report is well-formed and offline, has
// every study's figures, each embedded image decodes, and Debian's headless Chromium renders the page
// to a screenshot that is not blank.
TEST(Report, DemoReportDecodesAndRendersInHeadlessChromium) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a (the demo's figures need it)";
  ScratchDir dir;
  const auto demo = run_ledvae("demo --out " + (dir / "demo").string());
  ASSERT_EQ(demo.exit_code, 0) << demo.output;
  const std::string html = read_file_bytes(dir / "demo" / "report.html");
  expect_well_formed_and_offline(html);
  const std::vector<EmbeddedImage> embedded = embedded_images(html);
  std::set<std::string> names;
  for (size_t i = 0; i < embedded.size(); ++i) {
    const std::filesystem::path file = dir / ("embedded_" + std::to_string(i) + ".png");
    testing::write_text(file, embedded[i].png);
    const auto size = png_size(file);
    EXPECT_GT(size[0], 100) << embedded[i].name << " does not decode as a PNG";
    EXPECT_GT(size[1], 100) << embedded[i].name;
    names.insert(embedded[i].name);
  }
  for (const std::string figure : {"minus_log10_q.png", "effect_case.png", "effect_case_regions.png", "percentile.png", "displacement.png",
                                   "traversal_nose.png", "traversal_distances.png", "qq_worst.png", "distribution_grid.png", "scan.png",
                                   "fit_distance.png"})
    EXPECT_TRUE(names.count(figure)) << figure << " missing from the demo report";
  const std::string chromium = "chromium";
  ASSERT_EQ(std::system(("command -v " + chromium + " >/dev/null").c_str()), 0) << "chromium is not installed (./setup.sh installs it)";
  const std::filesystem::path shot = dir / "report.png";
  const std::string command = chromium + " --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars "
                              "--window-size=1100,1400 --screenshot=" + shot.string() + " file://" + (dir / "demo" / "report.html").string() +
                              " > " + (dir / "chromium.log").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << read_file_bytes(dir / "chromium.log");
  ASSERT_EQ(png_size(shot), (std::array<int, 2>{1100, 1400})) << read_file_bytes(dir / "chromium.log");
  const testing::PngImage image = testing::read_png(shot);
  std::set<int> colours;
  long dark = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const unsigned char* p = image.at(x, y);
      colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
      dark += p[0] < 128;
    }
  EXPECT_GT(colours.size(), 50u) << "the screenshot is (nearly) blank";
  EXPECT_GT(dark, 1100L * 1400 / 200) << "no text or figures in the screenshot";
}

}  // namespace
}  // namespace ledvae
