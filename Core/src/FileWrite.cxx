// SPDX-License-Identifier: BSD-3-Clause
// rbf::writeFileAtomically (rbf/FileFormat.h): temporary file in the target's folder, fsync,
// rename, fsync of the folder; the .rbf writer and the parallel index use it.
#include "FileFormatInternal.h"

#include <cerrno>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace rbf
{

using namespace fileio;

namespace
{

bool writeAll(int fd, const unsigned char* p, size_t n)
{
  while (n > 0)
  {
    ssize_t w = ::write(fd, p, n > (size_t(1) << 30) ? (size_t(1) << 30) : n);
    if (w < 0)
    {
      if (errno == EINTR)
        continue;
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

} // namespace

//------------------------------------------------------------------------------
bool writeFileAtomically(const std::string& path, const void* header, size_t headerBytes,
  const void* body, size_t bodyBytes, std::string* err)
{
  if (path.empty())
    return fail(err, "no file name");
  // The temporary file lives next to the target so rename() is atomic (same file system).
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  if (base.empty())
    return fail(err, "'" + path + "' names a folder, not a file");
  std::string tmpl = (slash == std::string::npos ? std::string() : dir) + "." + base + ".XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0)
    return fail(err, errnoText("cannot create a temporary file in the folder of", path));
  const std::string tmp(name.data());
  bool ok = writeAll(fd, static_cast<const unsigned char*>(header), headerBytes) &&
    writeAll(fd, static_cast<const unsigned char*>(body), bodyBytes);
  std::string why = ok ? std::string() : errnoText("cannot write", tmp);
  if (ok && ::fchmod(fd, 0644) != 0)
  {
    ok = false;
    why = errnoText("cannot set permissions of", tmp);
  }
  if (ok && ::fsync(fd) != 0)
  {
    ok = false;
    why = errnoText("cannot flush", tmp);
  }
  if (::close(fd) != 0 && ok)
  {
    ok = false;
    why = errnoText("cannot close", tmp);
  }
  if (ok && ::rename(tmp.c_str(), path.c_str()) != 0)
  {
    ok = false;
    why = errnoText("cannot rename the temporary file onto", path);
  }
  if (!ok)
  {
    ::unlink(tmp.c_str());
    return fail(err, why);
  }
  // Make the rename itself durable; failure here loses nothing already written.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0)
  {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

} // namespace rbf
