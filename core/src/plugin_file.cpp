// SPDX-License-Identifier: Apache-2.0
#include "plugin_file.hpp"

#include <elf.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "loader.hpp"

namespace sf {
namespace {

std::string mode_text(mode_t m) {
  char b[8];
  std::snprintf(b, sizeof b, "%04o", static_cast<unsigned>(m & 07777));
  return b;
}

// Why `st` (of `what`) may not be trusted, or "".
std::string unsafe(const std::string& what, const struct stat& st, bool folder) {
  const uid_t me = ::geteuid();
  if (st.st_uid != 0 && st.st_uid != me)
    return what + " is owned by user " + std::to_string(st.st_uid) + ", neither root nor this user (" +
           std::to_string(me) + ")";
  const bool sticky = folder && (st.st_mode & S_ISVTX);
  if ((st.st_mode & S_IWOTH) && !sticky)
    return what + " is writable by other users (mode " + mode_text(st.st_mode) + ")";
  if ((st.st_mode & S_IWGRP) && !sticky) return what + " is writable by its group (mode " + mode_text(st.st_mode) + ")";
  return "";
}

#if defined(__x86_64__)
constexpr uint16_t kMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr uint16_t kMachine = EM_AARCH64;
#else
constexpr uint16_t kMachine = EM_NONE;  // not checked
#endif

struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

bool read_at(int fd, void* buf, size_t n, off_t at) { return ::pread(fd, buf, n, at) == static_cast<ssize_t>(n); }

}  // namespace

std::string trusted_plugin_path(const std::string& path) {
  char buf[PATH_MAX];
  if (!::realpath(path.c_str(), buf)) throw LoadError(path + ": cannot resolve: " + std::strerror(errno));
  const std::string real = buf;
  const std::string via = real == path ? "" : " (" + path + " resolves to it)";
  struct stat st {};
  if (::stat(real.c_str(), &st) != 0) throw LoadError(real + ": cannot stat: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw LoadError(real + via + ": not a regular file; refusing to load it as a plugin");
  if (const std::string why = unsafe(real + via, st, false); !why.empty())
    throw LoadError(why + "; refusing to load plugins from it");
  // Every folder above it, from the file's own up to "/".
  for (std::string dir = real.substr(0, real.rfind('/'));; dir = dir.substr(0, dir.rfind('/'))) {
    const std::string d = dir.empty() ? "/" : dir;
    if (::stat(d.c_str(), &st) != 0) throw LoadError(d + ": cannot stat: " + std::strerror(errno));
    if (const std::string why = unsafe("folder " + d, st, true); !why.empty())
      throw LoadError(real + via + ": " + why + "; refusing to load plugins from it");
    if (dir.empty()) break;
  }
  return real;
}

void check_elf(const std::string& path) {
  const Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) throw LoadError(path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw LoadError(path + ": cannot stat: " + std::strerror(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  Elf64_Ehdr eh{};
  if (size < sizeof eh || !read_at(f.fd, &eh, sizeof eh, 0))
    throw LoadError(path + ": not a shared object: " + std::to_string(size) + " bytes, shorter than an ELF header");
  if (std::memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0) throw LoadError(path + ": not a shared object (no ELF magic)");
  if (eh.e_ident[EI_CLASS] != ELFCLASS64 || eh.e_ident[EI_DATA] != ELFDATA2LSB)
    throw LoadError(path + ": an ELF file for another kind of machine (not 64-bit little-endian)");
  if (eh.e_type != ET_DYN)
    throw LoadError(path + ": an ELF file but not a shared object (e_type " + std::to_string(eh.e_type) + ")");
  if (kMachine != EM_NONE && eh.e_machine != kMachine)
    throw LoadError(path + ": a shared object for another processor (e_machine " + std::to_string(eh.e_machine) + ")");
  auto within = [&](uint64_t off, uint64_t count, uint64_t each, const char* what) {
    if (each != 0 && count > (size - std::min(off, size)) / each)
      throw LoadError(path + ": truncated or damaged: its " + what + " (" + std::to_string(count) + " of " +
                      std::to_string(each) + " bytes at offset " + std::to_string(off) + ") reach past its end at " +
                      std::to_string(size) + " bytes");
    if (off > size) throw LoadError(path + ": truncated or damaged: its " + what + " start past its end");
  };
  if (eh.e_phentsize != sizeof(Elf64_Phdr)) throw LoadError(path + ": damaged: unexpected program header size");
  within(eh.e_phoff, eh.e_phnum, eh.e_phentsize, "program headers");
  if (eh.e_shnum) within(eh.e_shoff, eh.e_shnum, eh.e_shentsize, "section headers");
  for (uint16_t i = 0; i < eh.e_phnum; ++i) {
    Elf64_Phdr ph{};
    if (!read_at(f.fd, &ph, sizeof ph, static_cast<off_t>(eh.e_phoff + i * sizeof ph)))
      throw LoadError(path + ": cannot read program header " + std::to_string(i));
    if (ph.p_type == PT_LOAD) within(ph.p_offset, 1, ph.p_filesz, ("loadable segment " + std::to_string(i)).c_str());
  }
}

}  // namespace sf
