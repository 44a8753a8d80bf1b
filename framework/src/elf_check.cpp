#include "elf_check.hpp"

#include <elf.h>
#include <link.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <vector>

#include "fdi/error.hpp"

namespace fdi::detail {

namespace {

// The ELF structures of this host's class: the only ones its dynamic loader maps.
using Ehdr = ElfW(Ehdr);
using Phdr = ElfW(Phdr);
using Shdr = ElfW(Shdr);

constexpr unsigned char kHostClass = sizeof(ElfW(Addr)) == 8 ? ELFCLASS64 : ELFCLASS32;
constexpr unsigned char kHostData =
    std::endian::native == std::endian::little ? ELFDATA2LSB : ELFDATA2MSB;

// The machine this build runs on; EM_NONE (not checked) where it is not listed.
#if defined(__x86_64__)
constexpr std::uint16_t kHostMachine = EM_X86_64;
#elif defined(__i386__)
constexpr std::uint16_t kHostMachine = EM_386;
#elif defined(__aarch64__)
constexpr std::uint16_t kHostMachine = EM_AARCH64;
#elif defined(__arm__)
constexpr std::uint16_t kHostMachine = EM_ARM;
#elif defined(__riscv)
constexpr std::uint16_t kHostMachine = EM_RISCV;
#elif defined(__powerpc64__)
constexpr std::uint16_t kHostMachine = EM_PPC64;
#elif defined(__powerpc__)
constexpr std::uint16_t kHostMachine = EM_PPC;
#elif defined(__s390__)
constexpr std::uint16_t kHostMachine = EM_S390;
#elif defined(__mips__)
constexpr std::uint16_t kHostMachine = EM_MIPS;
#else
constexpr std::uint16_t kHostMachine = EM_NONE;
#endif

std::string MachineName(std::uint16_t machine) {
  switch (machine) {
    case EM_X86_64: return "x86-64";
    case EM_386: return "x86 (32-bit)";
    case EM_AARCH64: return "AArch64 (ARM 64-bit)";
    case EM_ARM: return "ARM (32-bit)";
    case EM_RISCV: return "RISC-V";
    case EM_PPC64: return "PowerPC 64";
    case EM_PPC: return "PowerPC";
    case EM_S390: return "IBM S/390";
    case EM_MIPS: return "MIPS";
    default: return "ELF machine " + std::to_string(machine);
  }
}

std::string TypeName(std::uint16_t type) {
  switch (type) {
    case ET_REL: return "an object file (ELF type REL), not a shared library";
    case ET_EXEC: return "an executable (ELF type EXEC), not a shared library";
    case ET_CORE: return "a core dump (ELF type CORE), not a shared library";
    default: return "of ELF type " + std::to_string(type) + ", not a shared library";
  }
}

std::string Bits(unsigned char elf_class) {
  return elf_class == ELFCLASS64 ? "64-bit" : "32-bit";
}

std::string ByteOrder(unsigned char data) {
  return data == ELFDATA2LSB ? "little-endian" : "big-endian";
}

class Checker {
 public:
  Checker(int fd, std::uint64_t size, const std::string& label)
      : fd_(fd), size_(size), label_(label) {}

  void Run() const {
    if (size_ == 0) Damaged("it is empty (0 bytes)");
    Ehdr header{};
    Read(0, &header, static_cast<std::size_t>(std::min<std::uint64_t>(size_, sizeof header)));
    CheckIdent(header.e_ident);
    if (size_ < sizeof header) {
      Damaged("it is " + std::to_string(size_) +
              " bytes long, shorter than an ELF header, which is " + std::to_string(sizeof header) +
              " bytes (a truncated copy?)");
    }
    CheckHeader(header);
    CheckSegments(header);
    CheckSections(header);
  }

 private:
  [[noreturn]] void Damaged(const std::string& what) const {
    throw ConfigError("Plugin library " + label_ + " is damaged: " + what +
                      "; rebuild or reinstall it.");
  }

  [[noreturn]] void Foreign(const std::string& what, const std::string& remedy) const {
    throw ConfigError("Plugin library " + label_ + " " + what + ": " + remedy + ".");
  }

  // Reads `length` bytes at `offset`, which the caller has checked lie within the file.
  void Read(std::uint64_t offset, void* out, std::size_t length) const {
    auto* bytes = static_cast<char*>(out);
    std::size_t done = 0;
    while (done < length) {
      const ssize_t n =
          ::pread(fd_, bytes + done, length - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const std::string reason = std::strerror(errno);
        throw ConfigError("Cannot read plugin library " + label_ + ": " + reason + ".");
      }
      if (n == 0) {
        Damaged("it ended at byte " + std::to_string(offset + done) +
                " while it was being read (was it being rewritten?)");
      }
      done += static_cast<std::size_t>(n);
    }
  }

  // Refuses a table or segment `what` of `length` bytes at `offset` that does not lie within the
  // file (with offsets no file can have, too).
  void Within(const std::string& what, std::uint64_t offset, std::uint64_t length) const {
    std::uint64_t end = 0;
    if (__builtin_add_overflow(offset, length, &end)) {
      Damaged("its " + what + " has an impossible offset (" + std::to_string(offset) + ")");
    }
    if (end > size_) {
      Damaged("it is " + std::to_string(size_) + " bytes long but its " + what + " ends at byte " +
              std::to_string(end) + " (a truncated copy?)");
    }
  }

  // The identification bytes present (a short file has only some).
  void CheckIdent(const unsigned char* ident) const {
    const std::size_t present = static_cast<std::size_t>(std::min<std::uint64_t>(size_, EI_NIDENT));
    if (std::memcmp(ident, ELFMAG, std::min<std::size_t>(present, SELFMAG)) != 0) {
      Foreign("is not a shared library",
              "it does not begin with the ELF signature (0x7f 'E' 'L' 'F'); replace it with a "
              "plugin library built for this fdi");
    }
    if (present > EI_CLASS && ident[EI_CLASS] != kHostClass) {
      if (ident[EI_CLASS] != ELFCLASS32 && ident[EI_CLASS] != ELFCLASS64) {
        Damaged("its ELF class byte is " + std::to_string(ident[EI_CLASS]) +
                ", neither 32- nor 64-bit");
      }
      Foreign("is a " + Bits(ident[EI_CLASS]) + " library, but this fdi is " + Bits(kHostClass),
              "rebuild the plugin for this machine");
    }
    if (present > EI_DATA && ident[EI_DATA] != kHostData) {
      if (ident[EI_DATA] != ELFDATA2LSB && ident[EI_DATA] != ELFDATA2MSB) {
        Damaged("its ELF byte-order byte is " + std::to_string(ident[EI_DATA]) +
                ", neither little- nor big-endian");
      }
      Foreign("is " + ByteOrder(ident[EI_DATA]) + ", but this machine is " + ByteOrder(kHostData),
              "rebuild the plugin for this machine");
    }
    if (present > EI_VERSION && ident[EI_VERSION] != EV_CURRENT) {
      Damaged("its ELF version is " + std::to_string(ident[EI_VERSION]) + ", not 1");
    }
  }

  void CheckHeader(const Ehdr& header) const {
    if (header.e_version != EV_CURRENT) {
      Damaged("its ELF header version is " + std::to_string(header.e_version) + ", not 1");
    }
    if (header.e_type != ET_DYN) {
      Foreign("is " + TypeName(header.e_type), "rebuild or reinstall the plugin");
    }
    if (kHostMachine != EM_NONE && header.e_machine != kHostMachine) {
      Foreign("is built for " + MachineName(header.e_machine) + ", but this machine is " +
                  MachineName(kHostMachine),
              "rebuild the plugin for this machine");
    }
    if (header.e_ehsize != sizeof(Ehdr)) {
      Damaged("its ELF header says it is " + std::to_string(header.e_ehsize) + " bytes long, not " +
              std::to_string(sizeof(Ehdr)));
    }
    if (header.e_phentsize != sizeof(Phdr)) {
      Damaged("its program headers are " + std::to_string(header.e_phentsize) +
              " bytes long each, not " + std::to_string(sizeof(Phdr)));
    }
    if (header.e_phnum == 0) Damaged("it has no program headers");
  }

  void CheckSegments(const Ehdr& header) const {
    const std::uint64_t table = std::uint64_t{header.e_phnum} * sizeof(Phdr);
    Within("program header table", header.e_phoff, table);
    std::vector<Phdr> segments(header.e_phnum);
    Read(header.e_phoff, segments.data(), static_cast<std::size_t>(table));
    bool loadable = false;
    bool dynamic = false;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const Phdr& segment = segments[i];
      if (segment.p_type != PT_LOAD && segment.p_type != PT_DYNAMIC) continue;
      loadable = loadable || segment.p_type == PT_LOAD;
      dynamic = dynamic || segment.p_type == PT_DYNAMIC;
      const std::string what = "segment " + std::to_string(i);
      Within(what, segment.p_offset, segment.p_filesz);
      if (segment.p_filesz > segment.p_memsz) {
        Damaged("its " + what + " is longer in the file (" + std::to_string(segment.p_filesz) +
                " bytes) than in memory (" + std::to_string(segment.p_memsz) + " bytes)");
      }
    }
    if (!loadable) Damaged("it has no loadable segment");
    if (!dynamic) Damaged("it has no dynamic segment");
  }

  // The section header table is the last thing in a library, so a truncated copy loses it first.
  void CheckSections(const Ehdr& header) const {
    if (header.e_shoff == 0) return;  // stripped of its section headers: nothing to check
    if (header.e_shentsize != sizeof(Shdr)) {
      Damaged("its section headers are " + std::to_string(header.e_shentsize) +
              " bytes long each, not " + std::to_string(sizeof(Shdr)));
    }
    std::uint64_t count = header.e_shnum;
    if (count == 0) {  // more sections than e_shnum holds: the count is in the first one
      Within("section header table", header.e_shoff, sizeof(Shdr));
      Shdr first{};
      Read(header.e_shoff, &first, sizeof first);
      count = first.sh_size;
    }
    std::uint64_t table = 0;
    if (__builtin_mul_overflow(count, std::uint64_t{sizeof(Shdr)}, &table)) {
      Damaged("it claims " + std::to_string(count) + " sections");
    }
    Within("section header table", header.e_shoff, table);
  }

  int fd_;
  std::uint64_t size_;
  const std::string& label_;
};

}  // namespace

void CheckElfLibrary(int fd, std::uint64_t size, const std::string& label) {
  Checker(fd, size, label).Run();
}

}  // namespace fdi::detail
