// Eigen <-> JSON helpers for the command line (matrices as row-major nested arrays).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

namespace rapr::cli {

template <typename Derived>
nlohmann::json ToJson(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json j = nlohmann::json::array();
  if (m.cols() == 1) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) j.push_back(m(i, 0));
    return j;
  }
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

/// A JSON input that is not what the command expects; `path` is the JSON key path (e.g.
/// `target.twist`).
struct JsonInputError {
  std::string path, what;
};

/// Reads a list of N numbers at `path`.
template <int N>
Eigen::Matrix<double, N, 1> VectorFromJson(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array() || j.size() != N)
    throw JsonInputError{path, "expected a list of " + std::to_string(N) + " numbers"};
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    if (!j[i].is_number())
      throw JsonInputError{path + "[" + std::to_string(i) + "]", "not a number"};
    v[i] = j[i].get<double>();
  }
  return v;
}

/// An NxN matrix given either as N diagonal entries or as N rows of N.
template <int N>
Eigen::Matrix<double, N, N> MatrixFromJson(const nlohmann::json& j, const std::string& path) {
  if (j.is_array() && j.size() == N && j[0].is_number())
    return VectorFromJson<N>(j, path).asDiagonal();
  if (!j.is_array() || j.size() != N)
    throw JsonInputError{path, "expected " + std::to_string(N) + " diagonal entries or " +
                                   std::to_string(N) + " rows of " + std::to_string(N)};
  Eigen::Matrix<double, N, N> m;
  for (int r = 0; r < N; ++r)
    m.row(r) = VectorFromJson<N>(j[r], path + "[" + std::to_string(r) + "]").transpose();
  return m;
}

/// Line and column (1-based) of byte offset `pos` in `text`.
inline std::pair<int, int> LineColumn(const std::string& text, size_t pos) {
  int line = 1, col = 1;
  for (size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

}  // namespace rapr::cli
