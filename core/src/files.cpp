// SPDX-License-Identifier: Apache-2.0
#include "files.hpp"

#include <openssl/evp.h>

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "value.hpp"

namespace sf {
namespace {

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a folder";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

}  // namespace

std::string not_a_regular_file(const std::string& path, uint64_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return errno == ENOENT ? "does not exist" : std::string("cannot stat: ") + std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return std::string("is ") + kind_of(st.st_mode) + ", not a regular file";
  if (static_cast<uint64_t>(st.st_size) > max_bytes)
    return "is " + std::to_string(st.st_size) + " bytes, more than the " + std::to_string(max_bytes) + " expected here";
  return "";
}

std::string not_writable_as_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  if (!S_ISREG(st.st_mode)) return std::string("is ") + kind_of(st.st_mode) + ", not a regular file to write";
  return "";
}

namespace {

// `p` absolute, with every symlink on it resolved, a dangling one at its end
// too (a writer opening it creates the file it points to). Bounded as the
// kernel bounds symlink chains.
std::string resolved_path(const std::string& p) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path cur = fs::absolute(p, ec);
  if (ec) return p;
  for (int hops = 0; hops < 40; ++hops) {
    const fs::path canon = fs::weakly_canonical(cur, ec);
    if (ec) return cur.lexically_normal().string();
    if (!fs::is_symlink(fs::symlink_status(canon, ec))) return canon.string();
    const fs::path target = fs::read_symlink(canon, ec);
    if (ec) return canon.string();
    cur = target.is_absolute() ? target : canon.parent_path() / target;
  }
  return cur.lexically_normal().string();
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  return resolved_path(a) == resolved_path(b);
}

std::optional<std::pair<size_t, size_t>> find_clash(const std::vector<FileUse>& uses) {
  for (size_t i = 0; i < uses.size(); ++i) {
    if (!uses[i].output || uses[i].path.empty()) continue;
    for (size_t j = 0; j < uses.size(); ++j) {
      if (j == i || uses[j].path.empty() || (uses[j].output && j > i)) continue;
      if (same_file(uses[i].path, uses[j].path)) return std::make_pair(i, j);
    }
  }
  return std::nullopt;
}

std::string clash_message(const FileUse& out, const FileUse& other) {
  const std::string same = out.path == other.path ? "" : " ('" + other.path + "')";
  return "'" + out.path + "' is the file " + other.key + same +
         (other.output ? " writes too: two writers would corrupt it" : " reads: writing it would destroy that input") +
         "; give " + out.key + " another path";
}

std::string file_clash(const std::vector<FileUse>& uses) {
  const auto c = find_clash(uses);
  return c ? uses[c->first].key + ": " + clash_message(uses[c->first], uses[c->second]) : "";
}

std::string file_refusal(const std::vector<FileUse>& uses) {
  if (std::string why = file_clash(uses); !why.empty()) return why;
  for (const auto& u : uses)
    if (!u.path.empty())
      if (const std::string why = u.output ? not_writable_as_file(u.path) : not_a_regular_file(u.path, u.max_bytes);
          !why.empty())
        return u.key + ": '" + u.path + "' " + why;
  return "";
}

std::string read_config_file(const std::string& path, const char* what) {
  if (const std::string why = not_a_regular_file(path, kMaxConfigBytes); !why.empty())
    throw ConfigError(path + ": " + what + " " + why);
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open " + what + ": " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {

std::string hex(const unsigned char* md, unsigned int n) {
  std::string out;
  char b[3];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    out += b;
  }
  return out;
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  return hex(md, n);
}

std::string sha256_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot read '" + path + "' for its SHA-256: " + std::strerror(errno));
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  bool ok = ctx && EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1;
  std::vector<unsigned char> buf(1 << 20);
  size_t got;
  while (ok && (got = std::fread(buf.data(), 1, buf.size(), f)) > 0) ok = EVP_DigestUpdate(ctx, buf.data(), got) == 1;
  const bool read_ok = !std::ferror(f);
  std::fclose(f);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  ok = ok && read_ok && EVP_DigestFinal_ex(ctx, md, &n) == 1;
  EVP_MD_CTX_free(ctx);
  if (!ok) throw std::runtime_error("cannot read '" + path + "' for its SHA-256");
  return hex(md, n);
}

}  // namespace sf
