// The genotype readers on files written byte by byte here: PLINK 1 .bed decoding (every 2-bit code, a
// sample count that is not a multiple of 4), VCF through htslib (GT, DS, haploid, multi-allelic), and
// the refusals of malformed input, each naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "analysis/core/errors.h"
#include "analysis/io/genotype_source.h"
#include "analysis/io/plink_bed.h"
#include "analysis/io/vcf_source.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::input_error_of;
using testing::ScratchDir;
using testing::write_text;

void write_bytes(const std::filesystem::path& p, const std::vector<unsigned char>& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// 5 samples (2 bytes per variant), 3 variants. Codes per sample, low bits first: 00 hom A1 (2),
// 01 missing, 10 het (1), 11 hom A2 (0).
void write_small_bed(const std::filesystem::path& prefix) {
  write_text(prefix.string() + ".fam", "f1 s1 0 0 1 -9\nf1 s2 0 0 2 -9\nf2 s3 0 0 1 -9\nf2 s4 0 0 2 -9\nf3 s5 0 0 1 -9\n");
  write_text(prefix.string() + ".bim", "1\trs1\t0\t100\tA\tG\n1\trs2\t0\t200\tC\tT\n2\trs3\t0\t50\tG\tA\n");
  // variant 1: 2, missing, 1, 0 | 2   -> byte0 = 00 01 10 11 (low first) = 0b11100100, byte1 = 00
  // variant 2: 0, 0, 0, 0 | 1         -> 0xFF, 0b10
  // variant 3: 1, 1, missing, 2 | 0   -> 10 10 01 00 = 0b00011010, 0b11
  write_bytes(prefix.string() + ".bed", {0x6c, 0x1b, 0x01, 0b11100100, 0x00, 0xFF, 0b10, 0b00011010, 0b11});
}

TEST(PlinkBed, DecodesEveryCodeAndThePartialLastByte) {
  ScratchDir dir;
  write_small_bed(dir / "g");
  PlinkBedSource bed(dir / "g");
  ASSERT_EQ(bed.samples().size(), 5u);
  EXPECT_EQ(bed.samples()[2].fid, "f2");
  EXPECT_EQ(bed.samples()[2].iid, "s3");
  GenotypeBlock block;
  ASSERT_TRUE(bed.next_block(2, block));
  ASSERT_EQ(block.variants.size(), 2u);
  EXPECT_EQ(block.variants[0].alt, "A");  // A1 is counted
  EXPECT_EQ(block.variants[0].ref, "G");
  EXPECT_EQ(block.variants[1].pos, 200);
  const float expected0[5] = {2, NAN, 1, 0, 2}, expected1[5] = {0, 0, 0, 0, 1};
  for (int i = 0; i < 5; ++i) {
    if (std::isnan(expected0[i])) EXPECT_TRUE(std::isnan(block.dosages(i, 0)));
    else EXPECT_EQ(block.dosages(i, 0), expected0[i]) << i;
    EXPECT_EQ(block.dosages(i, 1), expected1[i]) << i;
  }
  ASSERT_TRUE(bed.next_block(2, block));
  ASSERT_EQ(block.variants.size(), 1u);
  EXPECT_EQ(block.variants[0].chrom, "2");
  EXPECT_EQ(block.dosages(0, 0), 1);
  EXPECT_EQ(block.dosages(1, 0), 1);
  EXPECT_TRUE(std::isnan(block.dosages(2, 0)));
  EXPECT_EQ(block.dosages(3, 0), 2);
  EXPECT_EQ(block.dosages(4, 0), 0);
  EXPECT_FALSE(bed.next_block(2, block));
}

TEST(PlinkBed, MalformedFilesAreRefusedNamingTheFile) {
  ScratchDir dir;
  write_small_bed(dir / "g");
  write_bytes(dir / "g.bed", {0x6c, 0x1b, 0x01, 0, 0, 0, 0, 0});  // one byte short
  std::string e = input_error_of([&] { PlinkBedSource bed(dir / "g"); });
  EXPECT_NE(e.find("g.bed: 8 bytes, but 3 variants"), std::string::npos) << e;
  EXPECT_NE(e.find("need 9"), std::string::npos) << e;
  write_bytes(dir / "g.bed", {0x6c, 0x1b, 0x00, 0, 0, 0, 0, 0, 0});
  e = input_error_of([&] { PlinkBedSource bed(dir / "g"); });
  EXPECT_NE(e.find("individual-major"), std::string::npos) << e;
  write_bytes(dir / "g.bed", {'#', 'b', 0x01, 0, 0, 0, 0, 0, 0});
  e = input_error_of([&] { PlinkBedSource bed(dir / "g"); });
  EXPECT_NE(e.find("not a PLINK 1 .bed file"), std::string::npos) << e;
  write_small_bed(dir / "g");
  write_text(dir / "g.bim", "1\trs1\t0\t100\tA\tG\n1\trs2\t0\tx200\tC\tT\n2\trs3\t0\t50\tG\tA\n");
  e = input_error_of([&] {  // the .bim is read with the blocks
    PlinkBedSource bed(dir / "g");
    GenotypeBlock block;
    while (bed.next_block(2, block)) {
    }
  });
  EXPECT_NE(e.find("g.bim: line 2: position 'x200'"), std::string::npos) << e;
  write_text(dir / "g.fam", "f1 s1 0 0 1\n");
  e = input_error_of([&] { PlinkBedSource bed(dir / "g"); });
  EXPECT_NE(e.find("g.fam: line 1: 5 fields"), std::string::npos) << e;
}

TEST(OpenGenotypes, PicksTheReaderByName) {
  ScratchDir dir;
  write_small_bed(dir / "g");
  EXPECT_EQ(open_genotypes(dir / "g")->format(), "plink-bed");
  EXPECT_EQ(open_genotypes(dir / "g.bed")->format(), "plink-bed");
  write_text(dir / "d.csv", "subject,rs1\na,0\nb,2\n");
  EXPECT_EQ(open_genotypes(dir / "d.csv")->format(), "dosage-csv");
  EXPECT_THROW(open_genotypes(dir / "nothing"), UsageError);
}

const char* kVcfHeader =
    "##fileformat=VCFv4.2\n##contig=<ID=1>\n##contig=<ID=X>\n"
    "##FORMAT=<ID=GT,Number=1,Type=String,Description=\"Genotype\">\n";

TEST(VcfSource, GenotypeCallsCountTheAltAllele) {
  ScratchDir dir;
  write_text(dir / "g.vcf", std::string(kVcfHeader) +
                                "#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\tFORMAT\ta\tb\tc\n"
                                "1\t10\trs1\tA\tG\t.\t.\t.\tGT\t0/0\t0|1\t1/1\n"
                                "1\t20\trs2\tC\tT,G\t.\t.\t.\tGT\t0/0\t0/1\t1/2\n"
                                "1\t30\trs3\tG\tA\t.\t.\t.\tGT\t./.\t1/0\t0/0\n"
                                "X\t40\t.\tT\tC\t.\t.\t.\tGT\t1\t0\t0/1\n");
  VcfSource vcf(dir / "g.vcf");
  EXPECT_FALSE(vcf.uses_dosage_field());
  ASSERT_EQ(vcf.samples().size(), 3u);
  EXPECT_EQ(vcf.samples()[1].iid, "b");
  GenotypeBlock block;
  ASSERT_TRUE(vcf.next_block(10, block));
  ASSERT_EQ(block.variants.size(), 3u);  // rs2 has two ALT alleles: skipped
  EXPECT_EQ(vcf.skipped_multiallelic(), 1);
  EXPECT_EQ(block.variants[1].id, "rs3");
  EXPECT_EQ(block.variants[1].pos, 30);
  EXPECT_EQ(block.variants[2].chrom, "X");
  EXPECT_EQ(block.dosages(0, 0), 0);
  EXPECT_EQ(block.dosages(1, 0), 1);
  EXPECT_EQ(block.dosages(2, 0), 2);
  EXPECT_TRUE(std::isnan(block.dosages(0, 1)));
  EXPECT_EQ(block.dosages(1, 1), 1);
  EXPECT_EQ(block.dosages(0, 2), 1);  // haploid ALT
  EXPECT_EQ(block.dosages(1, 2), 0);
  EXPECT_FALSE(vcf.next_block(10, block));
}

TEST(VcfSource, DosagesComeFromDsWhenDeclared) {
  ScratchDir dir;
  write_text(dir / "g.vcf", std::string(kVcfHeader) + "##FORMAT=<ID=DS,Number=1,Type=Float,Description=\"Dosage\">\n"
                                "#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\tFORMAT\ta\tb\n"
                                "1\t10\trs1\tA\tG\t.\t.\t.\tGT:DS\t0/0:0.1\t0/1:1.25\n"
                                "1\t11\trs2\tA\tG\t.\t.\t.\tGT:DS\t0/0:.\t1/1:2\n");
  VcfSource vcf(dir / "g.vcf");
  EXPECT_TRUE(vcf.uses_dosage_field());
  GenotypeBlock block;
  ASSERT_TRUE(vcf.next_block(1, block));
  EXPECT_FLOAT_EQ(block.dosages(0, 0), 0.1f);
  EXPECT_FLOAT_EQ(block.dosages(1, 0), 1.25f);
  ASSERT_TRUE(vcf.next_block(1, block));
  EXPECT_TRUE(std::isnan(block.dosages(0, 0)));
  EXPECT_FLOAT_EQ(block.dosages(1, 0), 2.0f);
}

TEST(VcfSource, AVcfWithoutDsOrGtOrSamplesIsRefused) {
  ScratchDir dir;
  write_text(dir / "g.vcf", "##fileformat=VCFv4.2\n##contig=<ID=1>\n##FORMAT=<ID=AD,Number=R,Type=Integer,Description=\"depth\">\n"
                            "#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\tFORMAT\ta\n1\t10\trs1\tA\tG\t.\t.\t.\tAD\t3,4\n");
  std::string e = input_error_of([&] { VcfSource vcf(dir / "g.vcf"); });
  EXPECT_NE(e.find("neither FORMAT/DS nor FORMAT/GT"), std::string::npos) << e;
  write_text(dir / "s.vcf", "##fileformat=VCFv4.2\n##contig=<ID=1>\n#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\n1\t10\trs1\tA\tG\t.\t.\t.\n");
  e = input_error_of([&] { VcfSource vcf(dir / "s.vcf"); });
  EXPECT_NE(e.find("no samples"), std::string::npos) << e;
  write_text(dir / "bad.vcf", std::string(kVcfHeader) + "#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\tFORMAT\ta\n1\t10\trs1\tA\tG\t.\t.\t.\tGT\t0/1\n1\t12\n");
  VcfSource bad(dir / "bad.vcf");  // its second record stops after POS
  GenotypeBlock block;
  e = input_error_of([&] { bad.next_block(5, block); });
  EXPECT_NE(e.find("bad.vcf: record 2 is incomplete"), std::string::npos) << e;
}

}  // namespace
}  // namespace ledvae
