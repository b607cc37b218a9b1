// LAPACK's LU factorisation and inverse (dgetrf_, dgetri_) for small square matrices, in
// front of the system's LAPACK, for the processes that run Simbody.
//
// Why: Simbody inverts a free body's 6×6 articulated inertia with dgetrf + dgetri
// (SimTK::lapackInverse) at every Acceleration realization, twice a physics step. Debian's
// reference LAPACK spends about 11 000 instructions on it, most of them in the calls between its
// routines (ilaenv, lsame, xerbla checks, the BLAS behind each step), about a tenth of the
// physics (docs/physics.md, "Speed").
//
// Why it is exact: the code below is the reference algorithm as Debian's LAPACK 3.11 runs it at
// these sizes, one operation for one: dgetrf hands a matrix this small to the recursive dgetrf2
// (column halves: the left factored, its row swaps applied to the right, a unit lower
// triangular solve, a rank update, the right factored, its swaps applied back), the pivot is
// the first largest magnitude, a column is scaled by the reciprocal of its pivot; dgetri inverts
// U column by column (dtrti2: the diagonal's reciprocal, a triangular product, a scaling), then
// solves inv(A) L = inv(U) one column at a time from the right (the unblocked path, which the
// workspace of n that Simbody passes selects), then swaps columns back. The BLAS steps keep the
// reference BLAS's order, and where it skips a zero multiplier: Debian's BLAS 3.11 skips them in
// the triangular routines (dtrsm, dtrmv) and not in dgemm and dgemv, which multiply them out (a
// 0 × inf is NaN there, and -0 + 0 is +0); the tests tell both apart. There is no fused
// multiply-add on the baseline x86-64 target either side. The tests compare every output bit
// against the system's LAPACK on random, sparse, signed-zero, subnormal, huge and singular
// matrices of orders 1 to 16, and on turned spatial inertias.
//
// Anything else (not square, larger than kLargest, a leading dimension shorter than the order)
// goes to the system's LAPACK unchanged.
#include "host_sim/physics/next_definition.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <utility>

namespace {

constexpr int kLargest = 16;

using Getrf = void (*)(const int*, const int*, double*, const int*, int*, int*);
using Getri = void (*)(const int*, double*, const int*, const int*, double*, const int*, int*);

// Column-major element (i, j), 0-based, of a matrix with leading dimension lda.
inline double& at(double* a, int lda, int i, int j) { return a[i + j * lda]; }

// dlaswp with incx = 1: the row interchanges k1..k2 (1-based, as ipiv holds them) on n columns.
void swap_rows(int n, double* a, int lda, int k1, int k2, const int* ipiv) {
  for (int i = k1; i <= k2; ++i) {
    const int ip = ipiv[i - 1];
    if (ip != i)
      for (int k = 0; k < n; ++k) std::swap(at(a, lda, i - 1, k), at(a, lda, ip - 1, k));
  }
}

// dgetrf2: the recursive LU factorisation with partial pivoting of an m×n block.
void factor(int m, int n, double* a, int lda, int* ipiv, int& info) {
  info = 0;
  if (m == 0 || n == 0) return;
  if (m == 1) {
    ipiv[0] = 1;
    if (a[0] == 0.0) info = 1;
    return;
  }
  if (n == 1) {
    int p = 0;  // idamax: the first of the largest magnitudes
    double largest = std::fabs(a[0]);
    for (int i = 1; i < m; ++i) {
      if (std::fabs(a[i]) > largest) {
        p = i;
        largest = std::fabs(a[i]);
      }
    }
    ipiv[0] = p + 1;
    if (a[p] == 0.0) {
      info = 1;
      return;
    }
    if (p != 0) std::swap(a[0], a[p]);
    if (std::fabs(a[0]) >= DBL_MIN) {  // dlamch('S')
      const double r = 1.0 / a[0];
      for (int i = 1; i < m; ++i) a[i] = r * a[i];  // dscal
    } else {
      for (int i = 1; i < m; ++i) a[i] = a[i] / a[0];
    }
    return;
  }
  const int n1 = std::min(m, n) / 2, n2 = n - n1;
  int sub_info = 0;
  factor(m, n1, a, lda, ipiv, sub_info);
  if (info == 0 && sub_info > 0) info = sub_info;
  double* a12 = a + n1 * lda;
  swap_rows(n2, a12, lda, 1, n1, ipiv);
  // dtrsm('L', 'L', 'N', 'U', n1, n2, 1, A11, A12): A12 := inv(L11) A12.
  for (int j = 0; j < n2; ++j)
    for (int k = 0; k < n1; ++k)
      if (at(a12, lda, k, j) != 0.0)
        for (int i = k + 1; i < n1; ++i)
          at(a12, lda, i, j) = at(a12, lda, i, j) - at(a12, lda, k, j) * at(a, lda, i, k);
  // dgemm('N', 'N', m - n1, n2, n1, -1, A21, A12, 1, A22): A22 := A22 - A21 A12 (no zero skip).
  double* a21 = a + n1;
  double* a22 = a12 + n1;
  for (int j = 0; j < n2; ++j)
    for (int l = 0; l < n1; ++l) {
      const double t = -1.0 * at(a12, lda, l, j);
      for (int i = 0; i < m - n1; ++i) at(a22, lda, i, j) = at(a22, lda, i, j) + t * at(a21, lda, i, l);
    }
  factor(m - n1, n2, a22, lda, ipiv + n1, sub_info);
  if (info == 0 && sub_info > 0) info = sub_info + n1;
  for (int i = n1; i < std::min(m, n); ++i) ipiv[i] += n1;
  swap_rows(n1, a, lda, n1 + 1, std::min(m, n), ipiv);
}

// dgetri's unblocked path after dgetrf: inv(A) from its LU factors, in place.
void invert(int n, double* a, int lda, const int* ipiv, double* work, int& info) {
  info = 0;
  // dtrtri('U', 'N'): a zero on U's diagonal is reported, and nothing is inverted.
  for (int i = 0; i < n; ++i) {
    if (at(a, lda, i, i) == 0.0) {
      info = i + 1;
      return;
    }
  }
  // dtrti2('U', 'N'): inv(U) column by column.
  for (int j = 0; j < n; ++j) {
    at(a, lda, j, j) = 1.0 / at(a, lda, j, j);
    const double ajj = -at(a, lda, j, j);
    double* x = a + j * lda;
    // dtrmv('U', 'N', 'N', j, inv(U) so far, x): x := U x on the column above the diagonal.
    for (int c = 0; c < j; ++c) {
      if (x[c] != 0.0) {
        const double t = x[c];
        for (int i = 0; i < c; ++i) x[i] = x[i] + t * at(a, lda, i, c);
        x[c] = x[c] * at(a, lda, c, c);
      }
    }
    for (int i = 0; i < j; ++i) x[i] = ajj * x[i];  // dscal
  }
  // Solve inv(A) L = inv(U), a column at a time from the right.
  for (int j = n - 1; j >= 0; --j) {
    for (int i = j + 1; i < n; ++i) {
      work[i] = at(a, lda, i, j);
      at(a, lda, i, j) = 0.0;
    }
    // dgemv('N', n, n - j - 1, -1, A(:, j+1:), work(j+1:), 1, A(:, j)) (no zero skip).
    for (int c = j + 1; c < n; ++c) {
      const double t = -1.0 * work[c];
      for (int i = 0; i < n; ++i) at(a, lda, i, j) = at(a, lda, i, j) + t * at(a, lda, i, c);
    }
  }
  for (int j = n - 2; j >= 0; --j) {  // the column interchanges, dswap
    const int jp = ipiv[j] - 1;
    if (jp != j)
      for (int i = 0; i < n; ++i) std::swap(at(a, lda, i, j), at(a, lda, i, jp));
  }
}

bool handled(int m, int n, int lda) { return m == n && n >= 1 && n <= kLargest && lda >= n; }

}  // namespace

extern "C" void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info) {
  if (!handled(*m, *n, *lda)) {
    static const Getrf system_getrf = cfn::physics::detail::next_definition<Getrf>("small_lu", "dgetrf_");
    system_getrf(m, n, a, lda, ipiv, info);
    return;
  }
  factor(*m, *n, a, *lda, ipiv, *info);
}

extern "C" void dgetri_(const int* n, double* a, const int* lda, const int* ipiv, double* work, const int* lwork,
                        int* info) {
  // A workspace query, or a workspace too small for the unblocked path (an argument error the
  // system's LAPACK reports), goes to it.
  if (!handled(*n, *n, *lda) || *lwork < *n) {
    static const Getri system_getri = cfn::physics::detail::next_definition<Getri>("small_lu", "dgetri_");
    system_getri(n, a, lda, ipiv, work, lwork, info);
    return;
  }
  // dgetri records its optimal workspace (n × its block size, 64) first, and the size it used
  // (n) last; the first is overwritten unless it returns early.
  work[0] = static_cast<double>(*n * 64);
  invert(*n, a, *lda, ipiv, work, *info);
  if (*info == 0) work[0] = static_cast<double>(*n);
}
