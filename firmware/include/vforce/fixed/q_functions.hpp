// LOCAL PLACEHOLDER (not to be committed): double-based, replaced by the helper's version.
#pragma once
#include <cmath>
#include "vforce/fixed/q.hpp"
namespace vforce::fixed {
template <typename Raw, int F> struct QSinCos { Q<Raw, F> sin; Q<Raw, F> cos; };
template <typename Raw, int F> inline Q<Raw, F> sqrt(Q<Raw, F> x) { return Q<Raw, F>(std::sqrt(static_cast<double>(x))); }
template <typename Raw, int F> inline Q<Raw, F> exp(Q<Raw, F> x) { return Q<Raw, F>(std::exp(static_cast<double>(x))); }
template <typename Raw, int F> inline QSinCos<Raw, F> sin_cos(Q<Raw, F> x) { return {Q<Raw, F>(std::sin(static_cast<double>(x))), Q<Raw, F>(std::cos(static_cast<double>(x)))}; }
template <typename Raw, int F> inline Q<Raw, F> abs(Q<Raw, F> x) { return x < Q<Raw, F>() ? -x : x; }
template <typename Raw, int F> inline Q<Raw, F> minimum(Q<Raw, F> a, Q<Raw, F> b) { return b < a ? b : a; }
template <typename Raw, int F> inline Q<Raw, F> maximum(Q<Raw, F> a, Q<Raw, F> b) { return a < b ? b : a; }
template <typename Raw, int F> inline Q<Raw, F> negate_if(Q<Raw, F> x, bool c) { return c ? -x : x; }
}
