// `ledvae report`: well-formed, self-contained HTML whose embedded images decode.
#include "studies/report.h"

#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkSmartPointer.h>

#include <fstream>

#include "analysis/files.h"
#include "analysis/random.h"
#include "test_support.h"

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
  int buffer = 0, bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const int v = value(c);
    if (v < 0) ADD_FAILURE() << "not base64: " << c;
    buffer = (buffer << 6) | v;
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

TEST(Report, Base64MatchesRfc4648) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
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
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  for (const std::string tag : {"table", "section", "figure", "ul", "thead", "tbody", "caption", "figcaption", "h1", "h2", "p"})
    EXPECT_EQ(count(html, "<" + tag + ">") + count(html, "<" + tag + " "), count(html, "</" + tag + ">")) << tag;
  EXPECT_EQ(html.find("http://"), std::string::npos);  // nothing fetched from the network
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_NE(html.find("Headline numbers"), std::string::npos);
  EXPECT_NE(html.find("nose"), std::string::npos);
  EXPECT_NE(html.find("Provenance"), std::string::npos);
  // Every embedded image is the exact bytes of a PNG of the folder (compare adds its own chart when a
  // display is available); figure.png decodes to its size.
  size_t images = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "cmp")) images += entry.path().extension() == ".png";
  const std::string marker = "src=\"data:image/png;base64,";
  ASSERT_EQ(count(html, marker), images);
  bool found_figure = false;
  for (size_t at = html.find("<img alt=\""); at != std::string::npos; at = html.find("<img alt=\"", at + 1)) {
    const size_t name_begin = at + 10, name_end = html.find('"', name_begin);
    const std::string name = html.substr(name_begin, name_end - name_begin);
    const size_t begin = html.find(marker, at) + marker.size(), end = html.find('"', begin);
    const std::string png = base64_decode(html.substr(begin, end - begin));
    EXPECT_EQ(png, read_file_bytes(dir / "cmp" / name)) << name;
    if (name != "figure.png") continue;
    found_figure = true;
    testing::write_text(dir / "decoded.png", png);
    auto reader = vtkSmartPointer<vtkPNGReader>::New();
    reader->SetFileName((dir / "decoded.png").c_str());
    reader->Update();
    int dims[3];
    reader->GetOutput()->GetDimensions(dims);
    EXPECT_EQ(dims[0], 37);
    EXPECT_EQ(dims[1], 23);
  }
  EXPECT_TRUE(found_figure);
  EXPECT_EQ(run_ledvae("report --results " + dir.path().string() + " --out " + (dir / "bad.html").string()).exit_code, 3);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.html"));
}

}  // namespace
}  // namespace ledvae
