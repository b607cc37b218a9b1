// host_sim/physics/small_lu.cpp: dgetrf_ and dgetri_ give the system LAPACK's answers bit for
// bit (factors, pivots, info, the inverse, the workspace's first entry), and they are the ones
// the process calls.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

extern "C" void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);
extern "C" void dgetri_(const int* n, double* a, const int* lda, const int* ipiv, double* work, const int* lwork,
                        int* info);

namespace {

using Getrf = void (*)(const int*, const int*, double*, const int*, int*, int*);
using Getri = void (*)(const int*, double*, const int*, const int*, double*, const int*, int*);

struct Outcome {
  std::vector<double> lu, inverse;
  std::vector<int> ipiv;
  int getrf_info = 0, getri_info = 0;
  double work0 = 0.0;
};

// Factor and invert one matrix (column-major, leading dimension lda >= n) with the given pair.
Outcome run(Getrf getrf, Getri getri, std::vector<double> a, int n, int lda) {
  Outcome o;
  o.ipiv.assign(static_cast<std::size_t>(n), -1);
  getrf(&n, &n, a.data(), &lda, o.ipiv.data(), &o.getrf_info);
  o.lu = a;
  std::vector<double> work(static_cast<std::size_t>(n), -7.0);
  // As Simbody calls it (workspace n); a singular U too, which dgetri reports without inverting.
  getri(&n, a.data(), &lda, o.ipiv.data(), work.data(), &n, &o.getri_info);
  o.inverse = a;
  o.work0 = work[0];
  return o;
}

bool same_bits(const std::vector<double>& x, const std::vector<double>& y) {
  return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0);
}

// Every matrix through ours and the system's; the count of those that differ in any bit.
int differing(const std::vector<std::vector<double>>& matrices, int n, int lda) {
  const auto system_getrf = reinterpret_cast<Getrf>(dlsym(RTLD_NEXT, "dgetrf_"));
  const auto system_getri = reinterpret_cast<Getri>(dlsym(RTLD_NEXT, "dgetri_"));
  EXPECT_NE(system_getrf, nullptr);
  EXPECT_NE(system_getri, nullptr);
  if (system_getrf == nullptr || system_getri == nullptr) return -1;
  int bad = 0;
  for (std::size_t k = 0; k < matrices.size(); ++k) {
    const Outcome want = run(system_getrf, system_getri, matrices[k], n, lda);
    const Outcome got = run(&dgetrf_, &dgetri_, matrices[k], n, lda);
    const bool same = same_bits(got.lu, want.lu) && got.ipiv == want.ipiv && got.getrf_info == want.getrf_info &&
                      same_bits(got.inverse, want.inverse) && got.getri_info == want.getri_info &&
                      std::memcmp(&got.work0, &want.work0, sizeof(double)) == 0;
    if (!same && ++bad <= 3) {
      std::ostringstream where;
      for (std::size_t e = 0; e < got.lu.size(); ++e)
        if (std::memcmp(&got.lu[e], &want.lu[e], sizeof(double)) != 0)
          where << " lu[" << e << "] " << got.lu[e] << " (system " << want.lu[e] << ")";
      for (std::size_t e = 0; e < got.inverse.size() && e < want.inverse.size(); ++e)
        if (std::memcmp(&got.inverse[e], &want.inverse[e], sizeof(double)) != 0)
          where << " inverse[" << e << "] " << got.inverse[e] << " (system " << want.inverse[e] << ")";
      ADD_FAILURE() << "n " << n << " lda " << lda << " matrix " << k << ": getrf info " << got.getrf_info
                    << " (system " << want.getrf_info << "), getri info " << got.getri_info << " (system "
                    << want.getri_info << "), work[0] " << got.work0 << " (system " << want.work0 << ")"
                    << where.str();
    }
  }
  return bad;
}

std::vector<std::vector<double>> random_matrices(int n, int lda, int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> value(-2.0, 2.0);
  std::uniform_int_distribution<int> kind(0, 9);
  std::vector<std::vector<double>> out;
  for (int k = 0; k < count; ++k) {
    std::vector<double> a(static_cast<std::size_t>(lda * n), 1e300);  // padding rows: never read
    const int pattern = k % 5;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        double v = value(rng);
        const int c = kind(rng);
        if (pattern >= 2 && c < 4) v = 0.0;                     // sparse: zero multipliers skipped
        if (pattern == 3 && c == 4) v = -0.0;                   // signed zeros
        if (pattern == 4 && c == 5) v = std::ldexp(v, -1030);   // subnormal pivots: division, not scaling
        if (pattern == 4 && c == 6) v = std::ldexp(v, 600);
        a[static_cast<std::size_t>(i + j * lda)] = v;
      }
      if (pattern == 1) a[static_cast<std::size_t>(j + j * lda)] += 8.0;  // diagonally dominant: no swaps
    }
    if (k % 17 == 0 && n > 1)  // singular: two equal columns, or a zero column
      for (int i = 0; i < n; ++i)
        a[static_cast<std::size_t>(i + (n - 1) * lda)] = k % 34 == 0 ? a[static_cast<std::size_t>(i)] : 0.0;
    out.push_back(a);
  }
  return out;
}

TEST(SmallLu, IsTheLapackTheProcessCalls) {
  for (const char* name : {"dgetrf_", "dgetri_"}) {
    void* ours = dlsym(RTLD_DEFAULT, name);
    void* systems = dlsym(RTLD_NEXT, name);
    ASSERT_NE(ours, nullptr) << name;
    ASSERT_NE(systems, nullptr) << name;
    EXPECT_NE(ours, systems) << name << ": the first definition, which Simbody binds to, is this executable's";
  }
}

TEST(SmallLu, GivesTheSystemLapacksBitsForRandomSparseAndSingularMatrices) {
  for (int n = 1; n <= 16; ++n) {
    EXPECT_EQ(differing(random_matrices(n, n, 600, 100U + static_cast<std::uint32_t>(n)), n, n), 0) << "n " << n;
    EXPECT_EQ(differing(random_matrices(n, n + 3, 100, 200U + static_cast<std::uint32_t>(n)), n, n + 3), 0)
        << "n " << n << ", padded";
  }
}

// Larger orders go to the system's LAPACK (the comparison is then of it with itself, and shows
// that the forwarding works).
TEST(SmallLu, HandsLargerMatricesToTheSystemLapack) {
  EXPECT_EQ(differing(random_matrices(17, 17, 30, 7U), 17, 17), 0);
  EXPECT_EQ(differing(random_matrices(40, 41, 10, 8U), 40, 41), 0);
}

// The matrix Simbody inverts: a free body's articulated inertia, a 6×6 spatial inertia, turned.
TEST(SmallLu, GivesTheSystemLapacksBitsForSpatialInertias) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159);
  std::vector<std::vector<double>> matrices;
  for (int k = 0; k < 3000; ++k) {
    const double a = angle(rng), b = angle(rng), c = angle(rng);
    // R = Rz(a) Ry(b) Rx(c); the inertia diag(J) about the centre of mass, mass m at the origin.
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
                 sc = std::sin(c);
    const double r[3][3] = {{ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc},
                            {sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc},
                            {-sb, cb * sc, cb * cc}};
    const double j[3] = {0.0021, 0.0023, 0.0040}, mass = 0.6;
    std::vector<double> m(36, 0.0);
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) {
        double s = 0.0;
        for (int t = 0; t < 3; ++t) s += r[row][t] * j[t] * r[col][t];
        m[static_cast<std::size_t>(row + 6 * col)] = k % 10 == 0 ? (row == col ? j[row] : 0.0) : s;
      }
    for (int d = 3; d < 6; ++d) m[static_cast<std::size_t>(d + 6 * d)] = mass;
    matrices.push_back(m);
  }
  EXPECT_EQ(differing(matrices, 6, 6), 0);
}

}  // namespace
