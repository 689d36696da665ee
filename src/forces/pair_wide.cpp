// The wide pair kernels: four (AVX2) or eight (AVX-512) contacts per block, lane by lane
// the operations of pair_eval + law::update (see pair_wide.hpp for why this is bitwise the
// scalar kernel). The kernel is written once (pair_wide_block.inc) against a lane type L and
// compiled once per instruction set, each inside its own `#pragma GCC target` region and
// namespace; every function here has internal linkage, so no AVX2 or AVX-512 instruction can
// leak into the baseline code through a shared inline function.
#include "forces/pair_wide.hpp"

#include <cstdlib>
#include <cstring>

// GCC only: the lane types are compiled under `#pragma GCC target`, which Clang does not
// honour (a Clang build takes the scalar path).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PM2D_HAVE_WIDE_PATHS 1
#include <immintrin.h>
#endif

namespace pm2d::wide {

namespace {

bool cpu_has(Mode m) {
#ifdef PM2D_HAVE_WIDE_PATHS
  if (m == Mode::Avx2) return __builtin_cpu_supports("avx2");
  if (m == Mode::Avx512) return __builtin_cpu_supports("avx512f");
#endif
  return m == Mode::Scalar;
}

/// The widest path at most m that the CPU has.
Mode best_up_to(Mode m) {
  for (Mode c : {Mode::Avx512, Mode::Avx2})
    if (static_cast<int>(c) <= static_cast<int>(m) && cpu_has(c)) return c;
  return Mode::Scalar;
}

Mode initial_mode() {
  const char* env = std::getenv("PM2D_SIMD");
  if (env && (std::strcmp(env, "off") == 0 || std::strcmp(env, "scalar") == 0)) return Mode::Scalar;
  if (env && std::strcmp(env, "avx2") == 0) return best_up_to(Mode::Avx2);
  return best_up_to(Mode::Avx512);
}

Mode g_mode = initial_mode();

}  // namespace

Mode mode() { return g_mode; }
void set_mode(Mode m) { g_mode = best_up_to(m); }
const char* mode_name(Mode m) { return m == Mode::Avx512 ? "avx512" : m == Mode::Avx2 ? "avx2" : "scalar"; }
int lanes(Mode m) { return m == Mode::Avx512 ? 8 : m == Mode::Avx2 ? 4 : 1; }

#ifdef PM2D_HAVE_WIDE_PATHS

// std::min(a, b) is (b < a) ? b : a and MINPD(x, y) is (x < y) ? x : y, so std::min(a, b) is
// MINPD(b, a); likewise std::max(a, b) = (a < b) ? b : a = MAXPD(b, a) (the same for the
// 512-bit forms). The order matters only for ±0 and NaN, where it keeps the scalar result.
// Masks are whole lanes of ones (AVX2) or bits (AVX-512); sel(m, yes, no) takes yes where m.
#define PM2D_LANE [[gnu::always_inline]] static

#pragma GCC push_options
#pragma GCC target("avx2")
namespace {
namespace avx2 {
struct L {
  static constexpr int W = 4;
  using vd = __m256d;
  using mask = __m256d;
  using index = __m128i;
  PM2D_LANE vd set1(double x) { return _mm256_set1_pd(x); }
  PM2D_LANE vd zero() { return _mm256_setzero_pd(); }
  PM2D_LANE vd load(const Real* p) { return _mm256_loadu_pd(p); }
  PM2D_LANE void store(Real* p, vd v) { _mm256_storeu_pd(p, v); }
  PM2D_LANE vd add(vd a, vd b) { return _mm256_add_pd(a, b); }
  PM2D_LANE vd sub(vd a, vd b) { return _mm256_sub_pd(a, b); }
  PM2D_LANE vd mul(vd a, vd b) { return _mm256_mul_pd(a, b); }
  PM2D_LANE vd div(vd a, vd b) { return _mm256_div_pd(a, b); }
  PM2D_LANE vd sqrt(vd a) { return _mm256_sqrt_pd(a); }
  PM2D_LANE vd min(vd a, vd b) { return _mm256_min_pd(b, a); }
  PM2D_LANE vd max(vd a, vd b) { return _mm256_max_pd(b, a); }
  PM2D_LANE vd neg(vd a) { return _mm256_xor_pd(a, _mm256_set1_pd(-0.0)); }
  PM2D_LANE vd abs(vd a) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), a); }
  PM2D_LANE mask le(vd a, vd b) { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
  PM2D_LANE mask ge(vd a, vd b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
  PM2D_LANE mask neq(vd a, vd b) { return _mm256_cmp_pd(a, b, _CMP_NEQ_UQ); }
  PM2D_LANE mask and_(mask a, mask b) { return _mm256_and_pd(a, b); }
  PM2D_LANE mask or_(mask a, mask b) { return _mm256_or_pd(a, b); }
  PM2D_LANE mask andnot(mask a, mask b) { return _mm256_andnot_pd(a, b); }  ///< ~a & b
  PM2D_LANE int bits(mask m) { return _mm256_movemask_pd(m); }
  PM2D_LANE vd sel(mask m, vd yes, vd no) { return _mm256_blendv_pd(no, yes, m); }
  PM2D_LANE index load_index(const Index* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }
  /// x, y, vx, vy, ω of particles idx[0..3] from their 8-double state records (PairState): each
  /// record's first four doubles in one load, a 4×4 transpose, ω gathered from the records
  /// (the masked gather with every lane on: the unmasked intrinsic trips GCC 12's
  /// -Wmaybe-uninitialized; its 32-bit offsets 8 × index hold up to 2^28 particles)
  PM2D_LANE void load_states(const Real* state, const Index* idx, index iv, vd& x, vd& y, vd& vx, vd& vy, vd& w) {
    const vd r0 = _mm256_load_pd(state + 8 * static_cast<std::ptrdiff_t>(idx[0]));
    const vd r1 = _mm256_load_pd(state + 8 * static_cast<std::ptrdiff_t>(idx[1]));
    const vd r2 = _mm256_load_pd(state + 8 * static_cast<std::ptrdiff_t>(idx[2]));
    const vd r3 = _mm256_load_pd(state + 8 * static_cast<std::ptrdiff_t>(idx[3]));
    const vd l01 = _mm256_unpacklo_pd(r0, r1), h01 = _mm256_unpackhi_pd(r0, r1);  // (x0 x1 vx0 vx1), (y0 y1 vy0 vy1)
    const vd l23 = _mm256_unpacklo_pd(r2, r3), h23 = _mm256_unpackhi_pd(r2, r3);
    x = _mm256_permute2f128_pd(l01, l23, 0x20);
    vx = _mm256_permute2f128_pd(l01, l23, 0x31);
    y = _mm256_permute2f128_pd(h01, h23, 0x20);
    vy = _mm256_permute2f128_pd(h01, h23, 0x31);
    w = _mm256_mask_i32gather_pd(_mm256_setzero_pd(), state + 4, _mm_slli_epi32(iv, 3),
                                 _mm256_castsi256_pd(_mm256_set1_epi64x(-1)), 8);
  }
  /// adds (x_l, y_l, z_l) to the force-sum record (4 doubles) of particle idx[l], l = 0..3;
  /// the record's spare lane gets z_l too (never read)
  PM2D_LANE void add_sums(Real* sums, const Index* idx, vd x, vd y, vd z) {
    const __m256d t0 = _mm256_unpacklo_pd(x, y), t1 = _mm256_unpackhi_pd(x, y);  // (x0 y0 x2 y2), (x1 y1 x3 y3)
    const __m256d u0 = _mm256_unpacklo_pd(z, z), u1 = _mm256_unpackhi_pd(z, z);  // (z0 z0 z2 z2), (z1 z1 z3 z3)
    add_record(sums, idx[0], _mm256_permute2f128_pd(t0, u0, 0x20));
    add_record(sums, idx[1], _mm256_permute2f128_pd(t1, u1, 0x20));
    add_record(sums, idx[2], _mm256_permute2f128_pd(t0, u0, 0x31));
    add_record(sums, idx[3], _mm256_permute2f128_pd(t1, u1, 0x31));
  }
  PM2D_LANE void add_record(Real* sums, Index k, __m256d r) {
    Real* q = sums + 4 * static_cast<std::ptrdiff_t>(k);
    _mm256_store_pd(q, _mm256_add_pd(_mm256_load_pd(q), r));
  }
  /// crack bytes of four contacts → lanes that are intact (crack == 0)
  PM2D_LANE mask intact(const std::uint8_t* crack) {
    std::int32_t c4;
    std::memcpy(&c4, crack, 4);
    const __m256i cr = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(c4));
    return _mm256_castsi256_pd(_mm256_cmpeq_epi64(cr, _mm256_setzero_si256()));
  }
};
#include "forces/pair_wide_block.inc"
}  // namespace avx2
}  // namespace
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
namespace {
namespace avx512 {
struct L {
  static constexpr int W = 8;
  using vd = __m512d;
  using mask = __mmask8;
  using index = __m256i;
  PM2D_LANE __m512d bitwise(__m512i v) { return _mm512_castsi512_pd(v); }
  // sqrt, min, max, gather, widening, unpack and extract in their all-lanes masked forms (the plain ones trip GCC 12's
  // -Wmaybe-uninitialized: they are written with an undefined pass-through)
  PM2D_LANE vd set1(double x) { return _mm512_set1_pd(x); }
  PM2D_LANE vd zero() { return _mm512_setzero_pd(); }
  PM2D_LANE vd load(const Real* p) { return _mm512_loadu_pd(p); }
  PM2D_LANE void store(Real* p, vd v) { _mm512_storeu_pd(p, v); }
  PM2D_LANE vd add(vd a, vd b) { return _mm512_add_pd(a, b); }
  PM2D_LANE vd sub(vd a, vd b) { return _mm512_sub_pd(a, b); }
  PM2D_LANE vd mul(vd a, vd b) { return _mm512_mul_pd(a, b); }
  PM2D_LANE vd div(vd a, vd b) { return _mm512_div_pd(a, b); }
  PM2D_LANE vd sqrt(vd a) { return _mm512_maskz_sqrt_pd(0xFF, a); }
  PM2D_LANE vd min(vd a, vd b) { return _mm512_maskz_min_pd(0xFF, b, a); }
  PM2D_LANE vd max(vd a, vd b) { return _mm512_maskz_max_pd(0xFF, b, a); }
  // sign-bit logic on the integer side (the double forms are AVX512DQ; AVX512F suffices)
  PM2D_LANE vd neg(vd a) {
    return bitwise(_mm512_xor_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ull))));
  }
  PM2D_LANE vd abs(vd a) {
    return bitwise(_mm512_and_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(0x7fffffffffffffffll)));
  }
  PM2D_LANE mask le(vd a, vd b) { return _mm512_cmp_pd_mask(a, b, _CMP_LE_OQ); }
  PM2D_LANE mask ge(vd a, vd b) { return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ); }
  PM2D_LANE mask neq(vd a, vd b) { return _mm512_cmp_pd_mask(a, b, _CMP_NEQ_UQ); }
  PM2D_LANE mask and_(mask a, mask b) { return static_cast<mask>(a & b); }
  PM2D_LANE mask or_(mask a, mask b) { return static_cast<mask>(a | b); }
  PM2D_LANE mask andnot(mask a, mask b) { return static_cast<mask>(~a & b); }  ///< ~a & b
  PM2D_LANE int bits(mask m) { return m; }
  PM2D_LANE vd sel(mask m, vd yes, vd no) { return _mm512_mask_blend_pd(m, no, yes); }
  PM2D_LANE index load_index(const Index* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
  /// x, y, vx, vy, ω of particles idx[0..7] from their 8-double state records (PairState):
  /// one load per record and an 8×8 transpose of the five fields used
  PM2D_LANE void load_states(const Real* state, const Index* idx, index, vd& x, vd& y, vd& vx, vd& vy, vd& w) {
    vd r[8];
    for (int l = 0; l < 8; ++l) r[l] = _mm512_load_pd(state + 8 * static_cast<std::ptrdiff_t>(idx[l]));
    // record (x y vx vy w . . .): unpacklo of two gives (x0 x1 vx0 vx1 w0 w1 . .), unpackhi (y0 y1 vy0 vy1 . . . .)
    const vd l01 = _mm512_maskz_unpacklo_pd(0xFF, r[0], r[1]), h01 = _mm512_maskz_unpackhi_pd(0xFF, r[0], r[1]);
    const vd l23 = _mm512_maskz_unpacklo_pd(0xFF, r[2], r[3]), h23 = _mm512_maskz_unpackhi_pd(0xFF, r[2], r[3]);
    const vd l45 = _mm512_maskz_unpacklo_pd(0xFF, r[4], r[5]), h45 = _mm512_maskz_unpackhi_pd(0xFF, r[4], r[5]);
    const vd l67 = _mm512_maskz_unpacklo_pd(0xFF, r[6], r[7]), h67 = _mm512_maskz_unpackhi_pd(0xFF, r[6], r[7]);
    // (p0 p1 q0 q1 p2 p3 q2 q3): x0-3 then vx0-3 from pairs 01 and 23
    const __m512i pair = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);
    const vd lo03 = _mm512_permutex2var_pd(l01, pair, l23), lo47 = _mm512_permutex2var_pd(l45, pair, l67);
    const vd hi03 = _mm512_permutex2var_pd(h01, pair, h23), hi47 = _mm512_permutex2var_pd(h45, pair, h67);
    const __m512i low = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0), high = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
    x = _mm512_permutex2var_pd(lo03, low, lo47);
    vx = _mm512_permutex2var_pd(lo03, high, lo47);
    y = _mm512_permutex2var_pd(hi03, low, hi47);
    vy = _mm512_permutex2var_pd(hi03, high, hi47);
    const __m512i ws = _mm512_set_epi64(13, 12, 5, 4, 13, 12, 5, 4);  // (w0 w1 w2 w3) in the low half
    w = _mm512_maskz_shuffle_f64x2(0xFF, _mm512_permutex2var_pd(l01, ws, l23), _mm512_permutex2var_pd(l45, ws, l67), 0x44);
  }
  /// adds (x_l, y_l, z_l) to the force-sum record (4 doubles) of particle idx[l], l = 0..7:
  /// the lanes transposed into four registers of two records each; the spare lane gets z_l
  PM2D_LANE void add_sums(Real* sums, const Index* idx, vd x, vd y, vd z) {
    const __m512d t0 = _mm512_maskz_unpacklo_pd(0xFF, x, y), t1 = _mm512_maskz_unpackhi_pd(0xFF, x, y);  // (x0 y0 x2 y2 …), (x1 y1 x3 y3 …)
    const __m512d u0 = _mm512_maskz_unpacklo_pd(0xFF, z, z), u1 = _mm512_maskz_unpackhi_pd(0xFF, z, z);  // (z0 z0 z2 z2 …), (z1 z1 z3 z3 …)
    // records of lanes (0, 2) and (4, 6) from t0, u0; of (1, 3) and (5, 7) from t1, u1
    const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0), hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
    const __m512d r02 = _mm512_permutex2var_pd(t0, lo, u0), r46 = _mm512_permutex2var_pd(t0, hi, u0);
    const __m512d r13 = _mm512_permutex2var_pd(t1, lo, u1), r57 = _mm512_permutex2var_pd(t1, hi, u1);
    using A2 = avx2::L;  // a record is one 256-bit add, as on the AVX2 path
    A2::add_record(sums, idx[0], _mm512_maskz_extractf64x4_pd(0xF, r02, 0));
    A2::add_record(sums, idx[2], _mm512_maskz_extractf64x4_pd(0xF, r02, 1));
    A2::add_record(sums, idx[1], _mm512_maskz_extractf64x4_pd(0xF, r13, 0));
    A2::add_record(sums, idx[3], _mm512_maskz_extractf64x4_pd(0xF, r13, 1));
    A2::add_record(sums, idx[4], _mm512_maskz_extractf64x4_pd(0xF, r46, 0));
    A2::add_record(sums, idx[6], _mm512_maskz_extractf64x4_pd(0xF, r46, 1));
    A2::add_record(sums, idx[5], _mm512_maskz_extractf64x4_pd(0xF, r57, 0));
    A2::add_record(sums, idx[7], _mm512_maskz_extractf64x4_pd(0xF, r57, 1));
  }
  /// crack bytes of eight contacts → lanes that are intact (crack == 0)
  PM2D_LANE mask intact(const std::uint8_t* crack) {
    std::int64_t c8;
    std::memcpy(&c8, crack, 8);
    const __m512i cr = _mm512_maskz_cvtepu8_epi64(0xFF, _mm_cvtsi64_si128(c8));
    return _mm512_cmpeq_epi64_mask(cr, _mm512_setzero_si512());
  }
};
#include "forces/pair_wide_block.inc"
}  // namespace avx512
}  // namespace
#pragma GCC pop_options
#undef PM2D_LANE

template <law::Variant V, bool E>
void pair_range_wide(const PairColumns& c, const law::Params& p, Index begin, Index end, Real dt) {
  if (g_mode == Mode::Avx512) avx512::range<V, E>(c, p, begin, end, dt);
  else if (g_mode == Mode::Avx2) avx2::range<V, E>(c, p, begin, end, dt);
  else std::abort();  // the caller checks mode() first
}

#else

template <law::Variant V, bool E>
void pair_range_wide(const PairColumns&, const law::Params&, Index, Index, Real) {
  std::abort();  // mode() is never wide on this platform
}

#endif

#define PM2D_WIDE_INSTANCE(V)                                                                  \
  template void pair_range_wide<law::Variant::V, false>(const PairColumns&, const law::Params&, \
                                                        Index, Index, Real);                    \
  template void pair_range_wide<law::Variant::V, true>(const PairColumns&, const law::Params&, Index, Index, Real);
PM2D_WIDE_INSTANCE(Elastic)
PM2D_WIDE_INSTANCE(Softening)
PM2D_WIDE_INSTANCE(SofteningCap)
PM2D_WIDE_INSTANCE(Frictional)
#undef PM2D_WIDE_INSTANCE

}  // namespace pm2d::wide
