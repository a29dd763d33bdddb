// SPDX-License-Identifier: BSD-3-Clause
#include "RBFParallelIndex.h"

#include "vtkRBFOctreeFitter.h"

#include "rbf/FileFormat.h"

#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkStringArray.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace rbfvtk
{
namespace
{

bool fail(std::string* err, const std::string& m)
{
  if (err)
    *err = m;
  return false;
}

std::string escape(const std::string& s)
{
  std::string o;
  for (char c : s)
    switch (c)
    {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  return o;
}

bool unescape(const std::string& s, std::string& o)
{
  static const std::pair<const char*, char> names[] = { { "&amp;", '&' }, { "&lt;", '<' },
    { "&gt;", '>' }, { "&quot;", '"' }, { "&apos;", '\'' } };
  o.clear();
  for (size_t i = 0; i < s.size();)
  {
    if (s[i] != '&')
    {
      o += s[i++];
      continue;
    }
    bool known = false;
    for (const auto& n : names)
      if (s.compare(i, std::char_traits<char>::length(n.first), n.first) == 0)
      {
        o += n.second;
        i += std::char_traits<char>::length(n.first);
        known = true;
        break;
      }
    if (!known)
      return false;
  }
  return true;
}

using Attributes = std::map<std::string, std::string>;

void skipSpace(const std::string& t, size_t& pos)
{
  while (pos < t.size() && std::isspace(static_cast<unsigned char>(t[pos])))
    ++pos;
}

/// Attributes of the tag whose name ends at pos, up to "/>" (selfClosing) or ">".
bool parseAttributes(const std::string& t, size_t& pos, Attributes& attrs, bool& selfClosing,
  std::string* err)
{
  attrs.clear();
  for (;;)
  {
    skipSpace(t, pos);
    if (pos >= t.size())
      return fail(err, "the index ends inside a tag");
    if (t[pos] == '>' || t.compare(pos, 2, "/>") == 0)
    {
      selfClosing = t[pos] == '/';
      pos += selfClosing ? 2 : 1;
      return true;
    }
    const size_t nameStart = pos;
    while (pos < t.size() && (std::isalnum(static_cast<unsigned char>(t[pos])) || t[pos] == '_'))
      ++pos;
    const std::string name = t.substr(nameStart, pos - nameStart);
    skipSpace(t, pos);
    if (name.empty() || pos >= t.size() || t[pos] != '=')
      return fail(err, "malformed attribute at byte " + std::to_string(nameStart));
    ++pos;
    skipSpace(t, pos);
    if (pos >= t.size() || (t[pos] != '"' && t[pos] != '\''))
      return fail(err, "attribute " + name + " has no quoted value");
    const char quote = t[pos++];
    const size_t end = t.find(quote, pos);
    if (end == std::string::npos)
      return fail(err, "attribute " + name + " is not terminated");
    std::string value;
    if (!unescape(t.substr(pos, end - pos), value))
      return fail(err, "attribute " + name + " has an unknown entity");
    if (!attrs.emplace(name, value).second)
      return fail(err, "attribute " + name + " given twice");
    pos = end + 1;
  }
}

bool getNumbers(const Attributes& a, const char* name, double* v, int n, std::string* err)
{
  auto it = a.find(name);
  if (it == a.end())
    return fail(err, std::string("missing attribute ") + name);
  const char* s = it->second.c_str();
  for (int i = 0; i < n; ++i)
  {
    char* end = nullptr;
    v[i] = std::strtod(s, &end);
    if (end == s || !std::isfinite(v[i]))
      return fail(err, std::string("attribute ") + name + " needs " + std::to_string(n) +
          " finite numbers, got '" + it->second + "'");
    s = end;
  }
  while (*s && std::isspace(static_cast<unsigned char>(*s)))
    ++s;
  if (*s)
    return fail(err, std::string("attribute ") + name + " has more than " + std::to_string(n) +
        " numbers: '" + it->second + "'");
  return true;
}

bool getInts(const Attributes& a, const char* name, int* v, int n, std::string* err)
{
  double d[6];
  if (!getNumbers(a, name, d, n, err))
    return false;
  for (int i = 0; i < n; ++i)
  {
    if (d[i] != std::floor(d[i]) || std::fabs(d[i]) > 1e9)
      return fail(err, std::string("attribute ") + name + " needs integers");
    v[i] = static_cast<int>(d[i]);
  }
  return true;
}

std::string numbers(const double* v, int n)
{
  std::string s;
  char buf[40];
  for (int i = 0; i < n; ++i)
  {
    std::snprintf(buf, sizeof(buf), "%s%.17g", i ? " " : "", v[i]);
    s += buf;
  }
  return s;
}

std::string ints(const int* v, int n)
{
  std::string s;
  for (int i = 0; i < n; ++i)
    s += (i ? " " : "") + std::to_string(v[i]);
  return s;
}

std::string folderOf(const std::string& path)
{
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

bool near(double a, double b, double scale)
{
  return std::fabs(a - b) <= 1e-9 * std::max(1.0, scale);
}

/// Cells of ext per axis, a single-sample axis counting as one.
void cellRange(const int e[6], int a, long long& lo, long long& hi)
{
  lo = e[2 * a];
  hi = std::max<long long>(e[2 * a + 1], e[2 * a] + 1);
}

} // namespace

//------------------------------------------------------------------------------
void SetPieceFieldData(vtkFieldData* fd, const double pieceBounds[6], const double wholeBounds[6],
  const int pieceExtent[6], const int wholeExtent[6], int piece, int pieces,
  const double referenceRange[2], const std::string& arrayName)
{
  auto doubles = [fd](const char* name, const double* v, int n) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfTuples(n);
    for (int i = 0; i < n; ++i)
      a->SetValue(i, v[i]);
    fd->RemoveArray(name);
    fd->AddArray(a);
  };
  auto ints = [fd](const char* name, const int* v, int n) {
    vtkNew<vtkIntArray> a;
    a->SetName(name);
    a->SetNumberOfTuples(n);
    for (int i = 0; i < n; ++i)
      a->SetValue(i, v[i]);
    fd->RemoveArray(name);
    fd->AddArray(a);
  };
  doubles("RBFPieceBounds", pieceBounds, 6);
  doubles("RBFWholeBounds", wholeBounds, 6);
  doubles("RBFReferenceRange", referenceRange, 2);
  ints("RBFPieceExtent", pieceExtent, 6);
  ints("RBFWholeExtent", wholeExtent, 6);
  const int pieceOf[2] = { piece, pieces };
  ints("RBFPiece", pieceOf, 2);
  vtkNew<vtkStringArray> name;
  name->SetName("RBFArrayName");
  name->InsertNextValue(arrayName);
  fd->RemoveArray("RBFArrayName");
  fd->AddArray(name);
}

//------------------------------------------------------------------------------
std::string ParallelIndex::PieceFileName(const std::string& indexPath, int piece)
{
  const std::string folder = folderOf(indexPath);
  std::string stem = indexPath.substr(folder.size());
  const size_t dot = stem.find_last_of('.');
  if (dot != std::string::npos && dot > 0)
    stem.resize(dot);
  return folder + stem + "_" + std::to_string(piece) + ".rbf";
}

std::string ParallelIndex::PiecePath(const std::string& indexPath, size_t i) const
{
  const std::string& s = this->Pieces.at(i).source;
  return !s.empty() && s[0] == '/' ? s : folderOf(indexPath) + s;
}

bool ParallelIndex::IsIndexFile(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  char buf[256] = { 0 };
  f.read(buf, sizeof(buf) - 1);
  return std::string(buf, static_cast<size_t>(f.gcount())).find("<RBFParallelOctree") !=
    std::string::npos;
}

//------------------------------------------------------------------------------
bool ParallelIndex::Make(const std::string& indexPath, const int whole[6],
  const double origin[3], const double spacing[3], int pieces, int splitMode,
  const std::string& arrayName, const double referenceRange[2], std::string* err)
{
  this->ReferenceRange[0] = referenceRange[0];
  this->ReferenceRange[1] = referenceRange[1];
  std::copy(whole, whole + 6, this->WholeExtent);
  std::copy(origin, origin + 3, this->Origin);
  std::copy(spacing, spacing + 3, this->Spacing);
  vtkRBFOctreeFitter::ExtentBounds(origin, spacing, whole, this->WholeBounds);
  this->ArrayName = arrayName;
  this->Pieces.clear();
  if (pieces < 1 || static_cast<size_t>(pieces) > MaxPieces)
    return fail(err, "the number of pieces must be 1 to " + std::to_string(MaxPieces));
  for (int p = 0; p < pieces; ++p)
  {
    ParallelPiece piece;
    if (!vtkRBFOctreeFitter::PieceExtent(whole, p, pieces, splitMode, piece.extent))
      continue;
    const std::string file = PieceFileName(indexPath, p);
    piece.source = file.substr(folderOf(file).size());
    vtkRBFOctreeFitter::ExtentBounds(origin, spacing, piece.extent, piece.bounds);
    this->Pieces.push_back(piece);
  }
  if (this->Pieces.empty())
    return fail(err, "the whole extent " + ints(whole, 6) + " cannot be split into pieces");
  return this->Check(err);
}

//------------------------------------------------------------------------------
bool ParallelIndex::Check(std::string* err) const
{
  const int* W = this->WholeExtent;
  if (W[0] > W[1] || W[2] > W[3] || W[4] > W[5])
    return fail(err, "the whole extent " + ints(W, 6) + " is empty");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(this->Origin[a]) || !std::isfinite(this->Spacing[a]) ||
      this->Spacing[a] == 0)
      return fail(err, "origin and spacing must be finite and spacing non-zero");
  double b[6];
  vtkRBFOctreeFitter::ExtentBounds(this->Origin, this->Spacing, W, b);
  for (int i = 0; i < 6; ++i)
    if (!near(b[i], this->WholeBounds[i], std::fabs(b[i])))
      return fail(err, "WholeBounds do not match the whole extent, origin and spacing");
  if (this->Pieces.empty() || this->Pieces.size() > MaxPieces)
    return fail(err, "an index lists 1 to " + std::to_string(MaxPieces) + " pieces, this one " +
        std::to_string(this->Pieces.size()));
  long long cells = 1, sum = 0;
  for (int a = 0; a < 3; ++a)
  {
    long long lo, hi;
    cellRange(W, a, lo, hi);
    cells *= hi - lo;
  }
  for (size_t i = 0; i < this->Pieces.size(); ++i)
  {
    const ParallelPiece& p = this->Pieces[i];
    const std::string which = "piece " + std::to_string(i) + " (" + p.source + ")";
    if (p.source.empty())
      return fail(err, which + " names no file");
    long long c = 1;
    for (int a = 0; a < 3; ++a)
    {
      if (p.extent[2 * a] > p.extent[2 * a + 1] || p.extent[2 * a] < W[2 * a] ||
        p.extent[2 * a + 1] > W[2 * a + 1])
        return fail(err, which + ": extent " + ints(p.extent, 6) + " is empty or outside the whole");
      long long lo, hi;
      cellRange(p.extent, a, lo, hi);
      c *= hi - lo;
    }
    sum += c;
    vtkRBFOctreeFitter::ExtentBounds(this->Origin, this->Spacing, p.extent, b);
    for (int k = 0; k < 6; ++k)
      if (!near(b[k], p.bounds[k], std::fabs(b[k])))
        return fail(err, which + ": Bounds do not match its extent");
  }
  // The boxes tile the whole: the cells add up, and (for indexes small enough to compare
  // every pair) no two pieces share a cell.
  if (sum != cells)
    return fail(err, "the pieces' extents do not tile the whole extent (" + std::to_string(sum) +
        " cells against " + std::to_string(cells) + ")");
  if (this->Pieces.size() <= 4096)
    for (size_t i = 0; i < this->Pieces.size(); ++i)
      for (size_t j = 0; j < i; ++j)
      {
        long long overlap = 1;
        for (int a = 0; a < 3; ++a)
        {
          long long l1, h1, l2, h2;
          cellRange(this->Pieces[i].extent, a, l1, h1);
          cellRange(this->Pieces[j].extent, a, l2, h2);
          overlap *= std::max(0LL, std::min(h1, h2) - std::max(l1, l2));
        }
        if (overlap > 0)
          return fail(err, "pieces " + std::to_string(j) + " and " + std::to_string(i) + " overlap");
      }
  return true;
}

//------------------------------------------------------------------------------
bool ParallelIndex::Write(const std::string& path, std::string* err) const
{
  if (!this->Check(err))
    return false;
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n"
    << "<RBFParallelOctree version=\"1\" NumberOfPieces=\"" << this->Pieces.size()
    << "\" WholeExtent=\"" << ints(this->WholeExtent, 6) << "\" WholeBounds=\""
    << numbers(this->WholeBounds, 6) << "\" Origin=\"" << numbers(this->Origin, 3)
    << "\" Spacing=\"" << numbers(this->Spacing, 3) << "\" ReferenceRange=\""
    << numbers(this->ReferenceRange, 2) << "\" ArrayName=\"" << escape(this->ArrayName)
    << "\">\n";
  for (size_t i = 0; i < this->Pieces.size(); ++i)
  {
    const ParallelPiece& p = this->Pieces[i];
    o << "  <Piece Index=\"" << i << "\" Source=\"" << escape(p.source) << "\" Extent=\""
      << ints(p.extent, 6) << "\" Bounds=\"" << numbers(p.bounds, 6) << "\"/>\n";
  }
  o << "</RBFParallelOctree>\n";
  const std::string text = o.str();
  return rbf::writeFileAtomically(path, text.data(), text.size(), nullptr, 0, err);
}

//------------------------------------------------------------------------------
bool ParallelIndex::Read(const std::string& path, std::string* err)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
    return fail(err, "cannot open " + path);
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  if (size < 0 || static_cast<unsigned long long>(size) > MaxIndexBytes)
    return fail(err, path + " is not an index (larger than " + std::to_string(MaxIndexBytes) +
        " bytes)");
  f.seekg(0);
  std::string t(static_cast<size_t>(size), '\0');
  f.read(&t[0], size);
  if (f.gcount() != size)
    return fail(err, "cannot read " + path);
  std::string why;
  size_t pos = 0;
  skipSpace(t, pos);
  if (t.compare(pos, 5, "<?xml") == 0)
  {
    pos = t.find("?>", pos);
    if (pos == std::string::npos)
      return fail(err, path + ": unterminated XML declaration");
    pos += 2;
  }
  skipSpace(t, pos);
  const std::string root = "<RBFParallelOctree";
  if (t.compare(pos, root.size(), root) != 0)
    return fail(err, path + " is not a parallel RBF octree index (no <RBFParallelOctree>)");
  pos += root.size();
  Attributes a;
  bool closed = false;
  if (!parseAttributes(t, pos, a, closed, &why))
    return fail(err, path + ": " + why);
  if (closed)
    return fail(err, path + ": the index lists no pieces");
  if (a["version"] != "1")
    return fail(err, path + ": unsupported index version '" + a["version"] + "'");
  int count = 0;
  if (!getInts(a, "NumberOfPieces", &count, 1, &why) || !getInts(a, "WholeExtent", this->WholeExtent, 6, &why) ||
    !getNumbers(a, "WholeBounds", this->WholeBounds, 6, &why) ||
    !getNumbers(a, "Origin", this->Origin, 3, &why) ||
    !getNumbers(a, "Spacing", this->Spacing, 3, &why))
    return fail(err, path + ": " + why);
  if (count < 1 || static_cast<size_t>(count) > MaxPieces)
    return fail(err, path + ": NumberOfPieces must be 1 to " + std::to_string(MaxPieces));
  this->ArrayName = a.count("ArrayName") ? a["ArrayName"] : std::string();
  if (!getNumbers(a, "ReferenceRange", this->ReferenceRange, 2, &why))
    return fail(err, path + ": " + why);
  this->Pieces.assign(static_cast<size_t>(count), ParallelPiece());
  std::vector<bool> seen(static_cast<size_t>(count), false);
  for (;;)
  {
    skipSpace(t, pos);
    if (t.compare(pos, 20, "</RBFParallelOctree>") == 0)
    {
      pos += 20;
      break;
    }
    if (t.compare(pos, 7, "<Piece ") != 0 && t.compare(pos, 7, "<Piece\t") != 0)
      return fail(err, path + ": unexpected content at byte " + std::to_string(pos) +
          (pos >= t.size() ? " (the file is truncated)" : ""));
    pos += 6;
    if (!parseAttributes(t, pos, a, closed, &why))
      return fail(err, path + ": " + why);
    int index = -1;
    ParallelPiece p;
    if (!closed || !getInts(a, "Index", &index, 1, &why) ||
      !getInts(a, "Extent", p.extent, 6, &why) || !getNumbers(a, "Bounds", p.bounds, 6, &why))
      return fail(err, path + ": bad <Piece>: " + (closed ? why : "not self-closing"));
    if (index < 0 || index >= count || seen[static_cast<size_t>(index)])
      return fail(err, path + ": piece Index " + std::to_string(index) +
          " is out of range or repeated");
    p.source = a["Source"];
    seen[static_cast<size_t>(index)] = true;
    this->Pieces[static_cast<size_t>(index)] = p;
  }
  skipSpace(t, pos);
  if (pos != t.size())
    return fail(err, path + ": content after </RBFParallelOctree>");
  if (std::count(seen.begin(), seen.end(), true) != count)
    return fail(err, path + ": NumberOfPieces is " + std::to_string(count) + " but " +
        std::to_string(std::count(seen.begin(), seen.end(), true)) + " pieces are listed");
  if (!this->Check(&why))
    return fail(err, path + ": " + why);
  return true;
}

} // namespace rbfvtk
