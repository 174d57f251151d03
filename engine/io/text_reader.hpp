#pragma once
// A scanner over the text of a plotfile's Header, Cell_H or FAB header line. Every token knows its
// line, so every failure reads "<file> line N: <what> (expected X, got Y)". Numbers are range
// checked where they are read, so no caller ever allocates or loops from an unchecked count.
#include "amr/box.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace amrvr::io {

class TextReader {
public:
  TextReader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  // Integer token within [min, max]; "2.5" or "x" fail naming `what`.
  std::int64_t integer(const std::string& what, std::int64_t min, std::int64_t max);
  int int_in(const std::string& what, int min, int max) {
    return static_cast<int>(integer(what, min, max));
  }
  // Finite or non-finite real token ("nan", "inf" are accepted: min/max tables may hold them).
  double real(const std::string& what);
  // The rest of the current line (after skipping blanks, not newlines), trimmed.
  std::string rest_of_line(const std::string& what);
  // A run of characters that are neither whitespace nor one of ",()".
  std::string word(const std::string& what);
  void expect(char c, const std::string& what);
  // Skips blanks and newlines; true when the next character is c (not consumed).
  bool next_is(char c);
  // "(a,b,c)"
  amr::IntVect int_vect(const std::string& what, int min, int max);
  // "((lo) (hi) (type))": cell-centred boxes only, coordinates within +-max_coord.
  amr::Box box(const std::string& what, int max_coord);
  // Consumes the rest of the current line including its newline.
  void skip_line();
  [[nodiscard]] bool at_end();
  // Byte position just after the last consumed character.
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] const std::string& file() const { return file_; }

  // The next token quoted, or "end of file": the "got ..." of a message.
  [[nodiscard]] std::string describe_next();
  [[noreturn]] void fail(const std::string& what) const;
  [[noreturn]] void fail(const std::string& what, const std::string& expected,
                         const std::string& got) const;

private:
  void skip_space();        // blanks and newlines
  void skip_blanks();       // blanks only
  std::string_view token(); // may be empty

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// A whole text file (a plotfile's Header or Cell_H, an Enzo parameter file or hierarchy), at most
// 1 GiB; DataError "<file>: file not found" (or a directory, or unreadable) otherwise.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& p);

// Up to `max` characters of `s`, with control bytes escaped, quoted: for "got ..." in messages.
[[nodiscard]] std::string quote_for_message(std::string_view s, std::size_t max = 24);

} // namespace amrvr::io
