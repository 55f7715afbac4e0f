#include "analysis/io/npy.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "test_support.h"

namespace ledvae {
namespace {

TEST(Npy, HeaderIsExactlyWhatNumpyWrites) {
  // numpy.save of np.zeros((2, 3)) writes this 128-byte header (format 1.0).
  const std::string h = make_npy_header("<f8", {2, 3});
  ASSERT_EQ(h.size(), 128u);
  EXPECT_EQ(h.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_EQ(static_cast<unsigned char>(h[8]), 118);
  EXPECT_EQ(h.substr(10, 60), "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), } ");
  EXPECT_EQ(h.back(), '\n');
  EXPECT_NE(make_npy_header("<i8", {7}).find("'shape': (7,), }"), std::string::npos);
}

TEST(Npy, RoundTripsEveryType) {
  testing::ScratchDir dir;
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6.5;
  write_npy_matrix<double>(dir / "d.npy", m);
  write_npy_matrix<float>(dir / "f.npy", m);
  EXPECT_EQ(read_npy_matrix(dir / "d.npy"), m);
  EXPECT_EQ(read_npy_matrix(dir / "f.npy"), m);
  const std::int64_t big[] = {1, -2, 3000000000LL};
  write_npy<std::int64_t>(dir / "i.npy", big, {3});
  EXPECT_EQ(read_npy_integers(dir / "i.npy"), (std::vector<std::int64_t>{1, -2, 3000000000LL}));
  const std::int32_t small[] = {5, 6};
  write_npy<std::int32_t>(dir / "j.npy", small, {2, 1});
  EXPECT_EQ(read_npy(dir / "j.npy").shape, (std::vector<std::int64_t>{2, 1}));
  EXPECT_THROW(read_npy_integers(dir / "d.npy"), InputError);
}

TEST(Npy, RefusesFortranOrderUnknownTypesAndTruncation) {
  testing::ScratchDir dir;
  std::string fortran = make_npy_header("<f8", {2});
  fortran.replace(fortran.find("False"), 5, "True ");
  testing::write_text(dir / "f.npy", fortran + std::string(16, '\0'));
  EXPECT_THROW(read_npy(dir / "f.npy"), InputError);
  testing::write_text(dir / "u.npy", make_npy_header("<f8", {2}).replace(21, 3, "|u1") + std::string(2, '\0'));
  EXPECT_THROW(read_npy(dir / "u.npy"), InputError);
  testing::write_text(dir / "t.npy", make_npy_header("<f8", {4}) + std::string(8, '\0'));
  EXPECT_THROW(read_npy(dir / "t.npy"), InputError);
}

// A shape that is not a tuple of non-negative integers is bad input (exit 3), not an internal error.
TEST(Npy, RefusesAMalformedShape) {
  testing::ScratchDir dir;
  for (const std::string bad : {"(2, x)", "(-2,3)", "(2,3x)"}) {  // as long as "(2, 3)", so the header keeps its length
    std::string header = make_npy_header("<f8", {2, 3});
    header.replace(header.find("(2, 3)"), 6, bad);
    testing::write_text(dir / "s.npy", header + std::string(48, '\0'));
    try {
      read_npy(dir / "s.npy");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("malformed shape"), std::string::npos) << e.what();
    }
  }
}

// Found by fuzzing: a key at the end of the header without a value, or a shape without its parentheses,
// made substr throw std::out_of_range (exit 1); they are malformed headers (exit 3).
TEST(Npy, RefusesKeysWithoutValuesAndUnclosedShapes) {
  testing::ScratchDir dir;
  for (const std::string& dict : {std::string("{'descr': '<f8', 'fortran_order': False, 'shape':"),
                                  std::string("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3 }")}) {
    std::string header = "\x93NUMPY";
    header += '\x01';
    header += '\x00';
    header += static_cast<char>(dict.size());
    header += '\x00';
    testing::write_text(dir / "k.npy", header + dict);
    EXPECT_THROW(read_npy(dir / "k.npy"), InputError) << dict;
  }
}

// Found by fuzzing: extents whose product overflows 64 bits (undefined behaviour, then a wrapped count)
// are refused at the header, before any byte count is derived from them.
TEST(Npy, RefusesAShapeWhoseElementCountOverflows) {
  testing::ScratchDir dir;
  for (const std::vector<std::int64_t>& shape :
       {std::vector<std::int64_t>{1000000000, 10000040000}, std::vector<std::int64_t>{4611686018427387904, 4},
        std::vector<std::int64_t>{0, 10040000000}}) {  // the last holds nothing, but copying it walked 10^10 columns
    testing::write_text(dir / "o.npy", make_npy_header("<f8", shape));
    try {
      read_npy(dir / "o.npy");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("declares more elements than any file can hold"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace ledvae
