#pragma once
// A plain reference cosine for tests (independent of the retriever's SIMD scoring).

#include <cmath>

#include "vireskill/core/language_model.hpp"

namespace test_support {

inline double cosine(const vireskill::Embedding& a, const vireskill::Embedding& b) {
  double d = 0, na = 0, nb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d += double(a[i]) * b[i];
    na += double(a[i]) * a[i];
    nb += double(b[i]) * b[i];
  }
  return (na == 0 || nb == 0) ? 0.0 : d / std::sqrt(na * nb);
}

}  // namespace test_support
