// PCD and PLY header checks made before PCL reads a file (cloud_header.h).
#include "cloud_header.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "tem/point_cloud.h"

namespace climb::tem::internal {
namespace {

// a header longer than this is no header: PCL, Open3D and every format
// description write a few hundred bytes
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

// PCL keeps widths, heights and point counts in 32 bits
constexpr std::uint64_t kMaxCount = 0xffffffffULL;

// one line of a header: its number (from 1), its text and its words
struct Line {
  std::size_t number{0};
  std::string text;
  std::vector<std::string> words;
};

// a header's lines up to and including the last one, and the bytes after
// it; or, when there is no last line in the first kMaxHeaderBytes, the
// lines there are (`complete` false)
struct HeaderText {
  std::vector<Line> lines;
  bool complete{false};
  std::size_t bytes_read{0};
  std::uint64_t data_offset{0};
  std::uint64_t data_bytes{0};
  // the first bytes of the data (what of them was read with the header)
  std::string data_start;
};

// the words of a line, split where one of `separators` is
std::vector<std::string> Words(const std::string& text,
                               const char* separators) {
  std::vector<std::string> words;
  std::string word;
  for (const char c : text) {
    if (c != '\0' && std::strchr(separators, c)) {
      if (!word.empty()) words.push_back(std::move(word));
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) words.push_back(std::move(word));
  return words;
}

// the text of a line as a message quotes it: at most 60 characters, bytes
// that are not printable ASCII as \xNN
std::string Quoted(const std::string& text) {
  std::string out;
  for (const char c : text.substr(0, 60)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? std::string(1, c)
                                   : fmt::format("\\x{:02x}", u);
  }
  return "'" + out + (text.size() > 60 ? "…'" : "'");
}

[[noreturn]] void Fail(const std::filesystem::path& path, const Line& line,
                       const std::string& what) {
  throw CloudError(
      fmt::format("{}: line {}: {}", path.string(), line.number, what));
}

// reads the lines of a header up to the first one for which `last` holds,
// split into words at `separators`
template <typename IsLast>
HeaderText ReadHeader(const std::filesystem::path& path, const char* separators,
                      IsLast last) {
  std::error_code ec;
  const std::uint64_t file_size = std::filesystem::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  std::string bytes(std::min<std::uint64_t>(file_size, kMaxHeaderBytes), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (ec || !in) {
    throw CloudError(fmt::format("{}: could not be read", path.string()));
  }
  HeaderText header;
  header.bytes_read = bytes.size();
  std::size_t begin = 0;
  while (begin < bytes.size()) {
    const std::size_t newline = bytes.find('\n', begin);
    const std::size_t end =
        newline == std::string::npos ? bytes.size() : newline;
    Line line{header.lines.size() + 1, bytes.substr(begin, end - begin), {}};
    line.words = Words(line.text, separators);
    header.lines.push_back(std::move(line));
    begin = newline == std::string::npos ? bytes.size() : newline + 1;
    if (last(header.lines.back())) {
      header.complete = true;
      header.data_offset = begin;
      header.data_bytes = file_size - begin;
      header.data_start = bytes.substr(begin);
      break;
    }
  }
  return header;
}

// throws CloudError when `header` has no last line
void RequireComplete(const std::filesystem::path& path,
                     const HeaderText& header, const char* format,
                     const char* last_line) {
  if (header.complete) return;
  throw CloudError(
      fmt::format("{}: not a {} file: no {} line in its first {} bytes",
                  path.string(), format, last_line, header.bytes_read));
}

// a count written in decimal digits only (no sign, no exponent), at most
// `max`; nothing when it is not one
std::optional<std::uint64_t> ParseCount(const std::string& word,
                                        std::uint64_t max) {
  if (word.empty() || word.size() > 20) return std::nullopt;
  std::uint64_t value = 0;
  for (const char c : word) {
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t digit = static_cast<std::uint64_t>(c - '0');
    if (value > (max - digit) / 10) return std::nullopt;
    value = value * 10 + digit;
  }
  return value;
}

std::uint64_t CountAt(const std::filesystem::path& path, const Line& line,
                      std::size_t word, std::uint64_t max, const char* what) {
  const auto value = ParseCount(line.words.at(word), max);
  if (!value) {
    Fail(path, line,
         fmt::format("{} {} is not a count (decimal digits, at most {})", what,
                     Quoted(line.words.at(word)), max));
  }
  return *value;
}

// ---------------------------------------------------------------- PCD ---

// the keywords of a PCD v0.7 header in their order, and whether one may be
// left out
struct PcdKeyword {
  const char* name;
  bool optional;
};
constexpr std::array<PcdKeyword, 10> kPcdKeywords = {{
    {"VERSION", true},
    {"FIELDS", false},
    {"SIZE", false},
    {"TYPE", false},
    {"COUNT", true},
    {"WIDTH", false},
    {"HEIGHT", true},
    {"VIEWPOINT", true},
    {"POINTS", false},
    {"DATA", false},
}};

std::string PcdKeywordList() {
  std::vector<std::string> names;
  for (const PcdKeyword& k : kPcdKeywords) names.emplace_back(k.name);
  return fmt::format("{}", fmt::join(names, ", "));
}

struct PcdField {
  std::uint64_t size{4};
  std::uint64_t count{1};
};

// what the header says, line by line
struct Pcd {
  std::vector<PcdField> fields;
  std::uint64_t width{0}, height{1}, points{0};
  std::string data;
};

// checks the number of values of a per-field line (SIZE, TYPE, COUNT)
void RequirePerField(const std::filesystem::path& path, const Line& line,
                     const Pcd& pcd) {
  const std::size_t values = line.words.size() - 1;
  if (values != pcd.fields.size()) {
    Fail(path, line,
         fmt::format("{} has {} value{} for {} FIELDS", line.words[0], values,
                     values == 1 ? "" : "s", pcd.fields.size()));
  }
}

void ReadPerFieldLine(const std::filesystem::path& path, const Line& line,
                      Pcd* pcd) {
  const std::string& key = line.words[0];
  RequirePerField(path, line, *pcd);
  for (std::size_t i = 0; i < pcd->fields.size(); ++i) {
    const std::string& v = line.words[i + 1];
    PcdField& f = pcd->fields[i];
    if (key == "SIZE") {
      f.size = CountAt(path, line, i + 1, 8, "SIZE");
      if (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8) {
        Fail(path, line, fmt::format("SIZE {} is not 1, 2, 4 or 8", v));
      }
    } else if (key == "TYPE") {
      if (v != "I" && v != "U" && v != "F") {
        Fail(path, line, fmt::format("TYPE {} is not I, U or F", Quoted(v)));
      }
      if (v == "F" && f.size != 4 && f.size != 8) {
        Fail(path, line,
             fmt::format("TYPE F of SIZE {}: F is 4 or 8 bytes", f.size));
      }
    } else {
      // a field of more values than this is no point's field
      f.count = CountAt(path, line, i + 1, 1 << 16, "COUNT");
      if (f.count == 0) Fail(path, line, "COUNT 0: a field has 1 or more");
    }
  }
}

void RequireValues(const std::filesystem::path& path, const Line& line,
                   std::size_t n) {
  if (line.words.size() != n + 1) {
    Fail(path, line,
         fmt::format("{} has {} value{}; it takes {}", line.words[0],
                     line.words.size() - 1, line.words.size() == 2 ? "" : "s",
                     n));
  }
}

void ReadPcdLine(const std::filesystem::path& path, const Line& line,
                 Pcd* pcd) {
  const std::string& key = line.words[0];
  if (key == "FIELDS") {
    if (line.words.size() < 2) Fail(path, line, "FIELDS names no field");
    if (line.words.size() > 1025) Fail(path, line, "more than 1024 FIELDS");
    pcd->fields.assign(line.words.size() - 1, PcdField{});
  } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
    ReadPerFieldLine(path, line, pcd);
  } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
    RequireValues(path, line, 1);
    const std::uint64_t n = CountAt(path, line, 1, kMaxCount, key.c_str());
    (key == "WIDTH"    ? pcd->width
     : key == "HEIGHT" ? pcd->height
                       : pcd->points) = n;
  } else if (key == "VIEWPOINT") {
    RequireValues(path, line, 7);
    for (std::size_t i = 1; i < 8; ++i) {
      char* end = nullptr;
      const double v = std::strtod(line.words[i].c_str(), &end);
      if (*end != '\0' || !std::isfinite(v)) {
        Fail(path, line,
             fmt::format("VIEWPOINT value {} is not a number",
                         Quoted(line.words[i])));
      }
    }
  } else if (key == "DATA") {
    RequireValues(path, line, 1);
    pcd->data = line.words[1];
    if (pcd->data != "ascii" && pcd->data != "binary" &&
        pcd->data != "binary_compressed") {
      Fail(path, line,
           fmt::format("DATA {} is not ascii, binary or "
                       "binary_compressed",
                       Quoted(pcd->data)));
    }
  } else {
    RequireValues(path, line, 1);  // VERSION
  }
}

// the header's keywords in order, each line read into a Pcd
Pcd ReadPcdLines(const std::filesystem::path& path, const HeaderText& text) {
  Pcd pcd;
  std::size_t next = 0;  // the first keyword that may come next
  for (const Line& line : text.lines) {
    // PCL skips an empty line but ends its header at one of spaces only
    if (line.text.empty()) continue;
    if (line.words.empty()) Fail(path, line, "a line of spaces only");
    if (line.words[0][0] == '#') continue;
    const auto k = std::find_if(
        kPcdKeywords.begin(), kPcdKeywords.end(),
        [&](const PcdKeyword& kw) { return line.words[0] == kw.name; });
    if (k == kPcdKeywords.end()) {
      Fail(path, line,
           fmt::format("not a PCD file: {} is not a header line ({} or a # "
                       "comment)",
                       Quoted(line.text), PcdKeywordList()));
    }
    const auto at = static_cast<std::size_t>(k - kPcdKeywords.begin());
    if (at < next) {
      Fail(path, line,
           fmt::format("{} comes after {} or twice; the order is "
                       "{}",
                       k->name, kPcdKeywords[next - 1].name, PcdKeywordList()));
    }
    for (std::size_t i = next; i < at; ++i) {
      if (!kPcdKeywords[i].optional) {
        Fail(
            path, line,
            fmt::format("no {} line before {}", kPcdKeywords[i].name, k->name));
      }
    }
    next = at + 1;
    ReadPcdLine(path, line, &pcd);
  }
  return pcd;
}

// the data's length against what the header announces; `point_step` bytes
// a point, `values` numbers a point
void CheckPcdData(const std::filesystem::path& path, const Line& data_line,
                  const Pcd& pcd, const HeaderText& text) {
  std::uint64_t point_step = 0, values = 0;
  for (const PcdField& f : pcd.fields) {
    point_step += f.size * f.count;
    values += f.count;
  }
  const std::uint64_t n = pcd.points, bytes = text.data_bytes;
  const auto truncated = [&](const std::string& what) {
    Fail(path, data_line,
         fmt::format("the data is truncated or corrupt: the header announces "
                     "{} points of {} bytes; {}",
                     n, point_step, what));
  };
  if (n == 0) return;
  if (pcd.data == "binary" && n * point_step > bytes) {
    truncated(fmt::format("the file holds {} bytes of data", bytes));
  }
  // every value of a point is a word and a separator (the last newline may
  // be missing)
  if (pcd.data == "ascii" && 2 * n * values > bytes + 1) {
    truncated(
        fmt::format("the file holds {} bytes of text, too few for {} "
                    "values",
                    bytes, n * values));
  }
  if (pcd.data != "binary_compressed") return;
  std::uint32_t sizes[2] = {0, 0};  // compressed, uncompressed (PCL: native)
  if (bytes >= 8) {
    std::ifstream in(path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(text.data_offset));
    in.read(reinterpret_cast<char*>(sizes), sizeof sizes);
  }
  if (bytes < 8 || sizes[0] > bytes - 8) {
    truncated(
        fmt::format("its lzf block of {} bytes does not fit the {} "
                    "bytes of data",
                    sizes[0], bytes));
  }
  // lzf writes at least 3 bytes for every 264 it restores (a back reference
  // of the longest kind): more than 88 times its size is no lzf block
  if (sizes[1] != n * point_step || sizes[1] > 88ULL * sizes[0]) {
    truncated(fmt::format("its lzf block of {} bytes claims {} bytes", sizes[0],
                          sizes[1]));
  }
}

// PCL's PCD header reader goes on reading header lines after DATA (and
// matches a keyword by its first letters) until a line begins with none:
// data that begins with such lines would be read as a second header
void CheckPcdAfterData(const std::filesystem::path& path,
                       const HeaderText& text) {
  static constexpr const char* kPclPrefixes[] = {
      "VERSION", "FIELDS", "COLUMNS",   "SIZE",   "TYPE", "COUNT",
      "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  const std::string& data = text.data_start;
  std::size_t begin = 0, number = text.lines.size();
  while (begin < data.size()) {
    const std::size_t newline = data.find('\n', begin);
    const std::size_t end =
        newline == std::string::npos ? data.size() : newline;
    const Line line{++number, data.substr(begin, end - begin),
                    Words(data.substr(begin, end - begin), " \t\r")};
    begin = end + 1;
    if (line.text.empty()) continue;
    if (line.words.empty()) return;
    if (line.words[0][0] == '#') continue;
    for (const char* prefix : kPclPrefixes) {
      if (line.words[0].rfind(prefix, 0) == 0) {
        Fail(path, line,
             fmt::format("the data after DATA begins with {}, "
                         "which PCL would read as a header line",
                         Quoted(line.text)));
      }
    }
    return;
  }
}

// ---------------------------------------------------------------- PLY ---

constexpr std::array<std::pair<const char*, std::uint64_t>, 16> kPlyTypes = {{
    {"char", 1},
    {"uchar", 1},
    {"short", 2},
    {"ushort", 2},
    {"int", 4},
    {"uint", 4},
    {"float", 4},
    {"double", 8},
    {"int8", 1},
    {"uint8", 1},
    {"int16", 2},
    {"uint16", 2},
    {"int32", 4},
    {"uint32", 4},
    {"float32", 4},
    {"float64", 8},
}};

// the bytes of a PLY type; 0 when it is none
std::uint64_t PlyTypeSize(const std::string& type) {
  for (const auto& [name, size] : kPlyTypes) {
    if (type == name) return size;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  std::string type;
  // the bytes of one row's value, at least (a list's count alone)
  std::uint64_t min_bytes{0};
  bool is_list{false};
};

struct PlyElement {
  std::string name;
  std::uint64_t count{0};
  std::size_t line{0};
  std::vector<PlyProperty> properties;
};

struct Ply {
  std::string format;
  std::vector<PlyElement> elements;
  // obj_info num_cols and num_rows, and the line of each
  std::optional<std::uint64_t> cols, rows;
};

bool IsUcharType(const std::string& type) {
  return type == "uchar" || type == "uint8";
}

void ReadPlyProperty(const std::filesystem::path& path, const Line& line,
                     Ply* ply) {
  if (ply->elements.empty()) Fail(path, line, "a property before any element");
  PlyElement& element = ply->elements.back();
  const bool is_list = line.words.size() > 1 && line.words[1] == "list";
  if (line.words.size() != (is_list ? 5u : 3u)) {
    Fail(path, line,
         fmt::format("{} is not 'property TYPE NAME' or 'property list "
                     "COUNT_TYPE TYPE NAME'",
                     Quoted(line.text)));
  }
  PlyProperty p{line.words.back(), line.words[is_list ? 3 : 1], 0, is_list};
  if (PlyTypeSize(p.type) == 0) {
    Fail(path, line,
         fmt::format("type {} is not a PLY type (char, uchar, "
                     "short, ushort, int, uint, float, double, "
                     "int8 … float64)",
                     Quoted(p.type)));
  }
  p.min_bytes = PlyTypeSize(p.type);
  if (is_list) {
    const std::string& count_type = line.words[2];
    if (count_type != "uchar" && count_type != "ushort" &&
        count_type != "uint" && count_type != "uint8" &&
        count_type != "uint16" && count_type != "uint32") {
      Fail(path, line,
           fmt::format("a list's count type {} is not uchar, "
                       "ushort or uint",
                       Quoted(count_type)));
    }
    if (element.name == "vertex" || element.name == "camera") {
      Fail(path, line,
           fmt::format("a list property of the {} element is not "
                       "supported (a point has fixed fields)",
                       element.name));
    }
    p.min_bytes = PlyTypeSize(count_type);
  }
  for (const PlyProperty& q : element.properties) {
    if (q.name == p.name) {
      Fail(path, line,
           fmt::format("property {} of element {} is there twice", p.name,
                       element.name));
    }
  }
  element.properties.push_back(std::move(p));
}

void ReadPlyElement(const std::filesystem::path& path, const Line& line,
                    Ply* ply) {
  if (ply->format.empty())
    Fail(path, line, "an element before the format line");
  if (line.words.size() != 3) {
    Fail(path, line,
         fmt::format("{} is not 'element NAME COUNT'", Quoted(line.text)));
  }
  PlyElement e{line.words[1],
               CountAt(path, line, 2, kMaxCount, "the count"),
               line.number,
               {}};
  if (e.name == "range_grid") {
    Fail(path, line,
         "a range_grid element (an organized PCL cloud) is not "
         "supported; save the cloud unorganized");
  }
  for (const PlyElement& other : ply->elements) {
    if (other.name == e.name) {
      Fail(path, line, fmt::format("element {} is there twice", e.name));
    }
  }
  ply->elements.push_back(std::move(e));
}

bool HasElement(const Ply& ply, const std::string& name) {
  return std::any_of(ply.elements.begin(), ply.elements.end(),
                     [&](const PlyElement& e) { return e.name == name; });
}

void ReadPlyObjInfo(const std::filesystem::path& path, const Line& line,
                    Ply* ply) {
  if (line.words.size() != 3) {
    Fail(path, line,
         fmt::format("{} is not 'obj_info KEY VALUE'", Quoted(line.text)));
  }
  const std::string& key = line.words[1];
  if (key != "num_cols" && key != "num_rows") return;
  if (HasElement(*ply, "vertex")) {
    Fail(path, line,
         fmt::format("obj_info {} after the vertex element; it "
                     "comes before",
                     key));
  }
  // PCL reads these with atoi: a signed int
  (key == "num_cols" ? ply->cols : ply->rows) =
      CountAt(path, line, 2, 0x7fffffff, key.c_str());
}

void ReadPlyLine(const std::filesystem::path& path, const Line& line,
                 Ply* ply) {
  const std::string& key = line.words[0];
  if (key == "format") {
    if (!ply->format.empty()) Fail(path, line, "a second format line");
    if (line.words.size() != 3 || line.words[2] != "1.0" ||
        (line.words[1] != "ascii" && line.words[1] != "binary_little_endian" &&
         line.words[1] != "binary_big_endian")) {
      Fail(path, line,
           fmt::format("{} is not 'format ascii|binary_little_endian|"
                       "binary_big_endian 1.0'",
                       Quoted(line.text)));
    }
    ply->format = line.words[1];
  } else if (key == "element") {
    ReadPlyElement(path, line, ply);
  } else if (key == "property") {
    ReadPlyProperty(path, line, ply);
  } else if (key == "obj_info") {
    ReadPlyObjInfo(path, line, ply);
  } else if (key != "comment" && key != "end_header") {
    Fail(path, line,
         fmt::format("{} is not a PLY header line (format, comment, "
                     "obj_info, element, property or end_header)",
                     Quoted(line.text)));
  }
}

// PCL packs uchar red, green and blue into one rgb field and writes it when
// it reads blue, at the place of red: they must come as that triple
void CheckPlyColours(const std::filesystem::path& path, const Line& line,
                     const PlyElement& vertex) {
  const auto& ps = vertex.properties;
  int triples = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    for (const char* prefix : {"", "diffuse_"}) {
      const std::string red = std::string(prefix) + "red";
      const bool colour = ps[i].name == red ||
                          ps[i].name == std::string(prefix) + "green" ||
                          ps[i].name == std::string(prefix) + "blue";
      if (!colour || !IsUcharType(ps[i].type)) continue;
      const bool triple = ps[i].name == red && i + 2 < ps.size() &&
                          ps[i + 1].name == std::string(prefix) + "green" &&
                          ps[i + 2].name == std::string(prefix) + "blue" &&
                          IsUcharType(ps[i + 1].type) &&
                          IsUcharType(ps[i + 2].type);
      if (!triple) {
        Fail(path, line,
             fmt::format("uchar {} of the vertex element: uchar "
                         "colours are {}red, {}green, {}blue in "
                         "this order",
                         ps[i].name, prefix, prefix, prefix));
      }
      ++triples;
      i += 2;
    }
    if (ps[i].name == "alpha" && IsUcharType(ps[i].type) && triples == 0) {
      Fail(path, line,
           "uchar alpha of the vertex element comes after the "
           "uchar red, green and blue");
    }
  }
  if (triples > 1) {
    Fail(path, line,
         "the vertex element has two uchar colours (red and "
         "diffuse_red); it may have one");
  }
}

// every element's rows against the bytes of data, and the vertex element's
// size against obj_info
void CheckPlyData(const std::filesystem::path& path, const Line& end,
                  const Ply& ply, const HeaderText& text) {
  std::uint64_t need = 0;  // bytes (binary) or words (ascii), at least
  for (const PlyElement& e : ply.elements) {
    if (e.count > 0 && e.properties.empty()) {
      Fail(path, end,
           fmt::format("element {} (line {}) has {} rows but no "
                       "property",
                       e.name, e.line, e.count));
    }
    std::uint64_t row = 0;
    for (const PlyProperty& p : e.properties) {
      row += ply.format == "ascii" ? 1 : p.min_bytes;
    }
    // `need` was at most the file's size before: no overflow (a row is
    // at most 2^20 × 8 bytes, a count at most 2^32)
    need += e.count * row;
    const std::uint64_t have =
        ply.format == "ascii" ? (text.data_bytes + 1) / 2 : text.data_bytes;
    if (need > have) {
      Fail(path, end,
           fmt::format("the data is truncated or corrupt: the header "
                       "announces {} {} rows (line {}), which need at least "
                       "{} {} up to there; the file holds {} bytes of data",
                       e.count, e.name, e.line, need,
                       ply.format == "ascii" ? "values" : "bytes",
                       text.data_bytes));
    }
    if (e.name == "vertex") CheckPlyColours(path, Line{e.line, {}, {}}, e);
  }
}

}  // namespace

CloudHeader CheckPcdHeader(const std::filesystem::path& path) {
  const HeaderText text =
      // PCL splits a PCD line at spaces, tabs and carriage returns only
      ReadHeader(path, " \t\r", [](const Line& line) {
        return !line.words.empty() && line.words[0] == "DATA";
      });
  const Pcd pcd = ReadPcdLines(path, text);
  RequireComplete(path, text, "PCD", "DATA");
  const Line& data = text.lines.back();
  if (pcd.width * pcd.height != pcd.points) {
    Fail(path, data,
         fmt::format("POINTS {} is not WIDTH {} × HEIGHT {}", pcd.points,
                     pcd.width, pcd.height));
  }
  CheckPcdData(path, data, pcd, text);
  CheckPcdAfterData(path, text);
  return CloudHeader{pcd.points};
}

CloudHeader CheckPlyHeader(const std::filesystem::path& path) {
  const HeaderText text =
      // PCL's PLY parser splits at what isspace() takes for a space
      ReadHeader(path, " \t\r\v\f", [](const Line& line) {
        return line.words.size() == 1 && line.words[0] == "end_header";
      });
  if (text.lines.empty()) RequireComplete(path, text, "PLY", "end_header");
  if (text.lines[0].words != std::vector<std::string>{"ply"} ||
      text.lines[0].text.rfind("ply", 0) != 0) {
    Fail(path, text.lines[0], "not a PLY file: its first line is not 'ply'");
  }
  Ply ply;
  for (std::size_t i = 1; i < text.lines.size(); ++i) {
    const Line& line = text.lines[i];
    if (line.words.empty()) continue;
    // PCL's obj_info reader asserts that the line starts with its keyword
    if (line.text.rfind(line.words[0], 0) != 0) {
      Fail(path, line, "a header line starts with a space");
    }
    ReadPlyLine(path, line, &ply);
  }
  RequireComplete(path, text, "PLY", "end_header");
  const Line& end = text.lines.back();
  if (ply.format.empty()) Fail(path, end, "no format line before end_header");
  CheckPlyData(path, end, ply, text);
  std::uint64_t vertices = 0;
  for (const PlyElement& e : ply.elements) {
    if (e.name == "vertex") vertices = e.count;
  }
  if (ply.cols && ply.rows && *ply.cols * *ply.rows != vertices) {
    Fail(path, end,
         fmt::format("obj_info num_cols {} × num_rows {} is not "
                     "the {} vertices",
                     *ply.cols, *ply.rows, vertices));
  }
  return CloudHeader{vertices};
}

}  // namespace climb::tem::internal
