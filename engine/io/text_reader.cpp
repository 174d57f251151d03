#include "io/text_reader.hpp"

#include "core/error.hpp"

#include <charconv>
#include <cmath>
#include <fstream>

namespace amrvr::io {
namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}
bool is_delim(char c) {
  return is_blank(c) || c == '\n' || c == ',' || c == '(' || c == ')';
}

// Text metadata of real outputs is kilobytes to a few hundred megabytes.
constexpr std::uintmax_t kMaxTextFile = std::uintmax_t{1} << 30;

} // namespace

std::string read_text_file(const std::filesystem::path& p) {
  std::error_code ec;
  const auto status = std::filesystem::status(p, ec);
  if (!std::filesystem::exists(status)) throw DataError(p.string() + ": file not found");
  if (std::filesystem::is_directory(status))
    throw DataError(p.string() + ": is a directory, expected a file");
  const std::uintmax_t size = std::filesystem::file_size(p, ec);
  if (ec) throw DataError(p.string() + ": cannot read (" + ec.message() + ")");
  if (size > kMaxTextFile)
    throw DataError(p.string() + ": " + std::to_string(size) + " bytes, more than the " +
                    std::to_string(kMaxTextFile) + " a text file amrvr reads may have");
  std::ifstream f(p, std::ios::binary);
  if (!f) throw DataError(p.string() + ": cannot open for reading");
  std::string s(static_cast<std::size_t>(size), '\0');
  f.read(s.data(), static_cast<std::streamsize>(size));
  s.resize(static_cast<std::size_t>(f.gcount()));
  return s;
}

std::string quote_for_message(std::string_view s, std::size_t max) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < max; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 32 && c < 127) {
      out += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (s.size() > max) out += "...";
  return out + "'";
}

void TextReader::fail(const std::string& what) const {
  throw DataError(file_ + " line " + std::to_string(line_) + ": " + what);
}

void TextReader::fail(const std::string& what, const std::string& expected,
                      const std::string& got) const {
  fail(what + " (expected " + expected + ", got " + got + ")");
}

void TextReader::skip_blanks() {
  while (pos_ < text_.size() && is_blank(text_[pos_]))
    ++pos_;
}

void TextReader::skip_space() {
  while (pos_ < text_.size() && (is_blank(text_[pos_]) || text_[pos_] == '\n')) {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
}

bool TextReader::at_end() {
  skip_space();
  return pos_ >= text_.size();
}

std::string TextReader::describe_next() {
  skip_space();
  if (pos_ >= text_.size()) return "end of file";
  std::size_t end = pos_;
  while (end < text_.size() && !is_delim(text_[end]))
    ++end;
  if (end == pos_) end = pos_ + 1;
  return quote_for_message(text_.substr(pos_, end - pos_));
}

std::string_view TextReader::token() {
  skip_space();
  const std::size_t start = pos_;
  while (pos_ < text_.size() && !is_delim(text_[pos_]))
    ++pos_;
  return text_.substr(start, pos_ - start);
}

std::int64_t TextReader::integer(const std::string& what, std::int64_t min, std::int64_t max) {
  skip_space();
  const std::size_t start = pos_;
  const std::string_view t = token();
  std::int64_t v = 0;
  const auto* first = t.data();
  if (!t.empty() && t.front() == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), v);
  if (t.empty() || ec != std::errc{} || ptr != t.data() + t.size()) {
    pos_ = start;
    fail(what, "an integer", t.empty() ? describe_next() : quote_for_message(t));
  }
  if (v < min || v > max)
    fail(what, "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]",
         std::to_string(v));
  return v;
}

double TextReader::real(const std::string& what) {
  skip_space();
  const std::size_t start = pos_;
  const std::string_view t = token();
  double v = 0;
  const auto* first = t.data();
  if (!t.empty() && t.front() == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), v);
  // Out-of-range values ("1e999") are absurd in a plotfile and rejected like garbage.
  if (t.empty() || ec != std::errc{} || ptr != t.data() + t.size()) {
    pos_ = start;
    fail(what, "a real number", t.empty() ? describe_next() : quote_for_message(t));
  }
  return v;
}

std::string TextReader::rest_of_line(const std::string& what) {
  skip_blanks();
  if (pos_ >= text_.size()) fail(what, "a line", "end of file");
  std::size_t end = pos_;
  while (end < text_.size() && text_[end] != '\n')
    ++end;
  std::size_t last = end;
  while (last > pos_ && is_blank(text_[last - 1]))
    --last;
  std::string s(text_.substr(pos_, last - pos_));
  pos_ = end;
  return s;
}

std::string TextReader::word(const std::string& what) {
  const std::string_view t = token();
  if (t.empty()) fail(what, "a word", describe_next());
  return std::string(t);
}

void TextReader::expect(char c, const std::string& what) {
  skip_space();
  if (pos_ >= text_.size() || text_[pos_] != c)
    fail(what, quote_for_message(std::string_view(&c, 1)), describe_next());
  ++pos_;
}

bool TextReader::next_is(char c) {
  skip_space();
  return pos_ < text_.size() && text_[pos_] == c;
}

amr::IntVect TextReader::int_vect(const std::string& what, int min, int max) {
  amr::IntVect v{};
  expect('(', what);
  for (int d = 0; d < 3; ++d) {
    if (d > 0) expect(',', what);
    v[static_cast<std::size_t>(d)] = int_in(what + " component " + std::to_string(d), min, max);
  }
  if (next_is(',')) fail(what + ": more than 3 components (only 3-D data is supported)");
  expect(')', what);
  return v;
}

amr::Box TextReader::box(const std::string& what, int max_coord) {
  expect('(', what);
  amr::Box b;
  b.lo = int_vect(what + " lo", -max_coord, max_coord);
  b.hi = int_vect(what + " hi", -max_coord, max_coord);
  const amr::IntVect type = int_vect(what + " index type", 0, 1);
  if (type != amr::IntVect{0, 0, 0})
    fail(what, "a cell-centred box (index type (0,0,0))",
         "(" + std::to_string(type[0]) + "," + std::to_string(type[1]) + "," +
             std::to_string(type[2]) + ")");
  expect(')', what);
  if (b.empty()) fail(what + ": empty box " + b.str());
  return b;
}

void TextReader::skip_line() {
  while (pos_ < text_.size() && text_[pos_] != '\n')
    ++pos_;
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
}

} // namespace amrvr::io
