// SPDX-License-Identifier: Apache-2.0
// The loader against real test plugins: good, built for another ABI, one
// whose create throws, one without the descriptor symbol; and the files it
// must refuse before anything of them runs: writable or owned by another
// user anywhere on the path (symlinks resolved), not a regular file, not a
// whole shared object.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/src/loader.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kDir = STRAINFLOW_TEST_PLUGIN_DIR;
std::string plugin(const std::string& name) { return kDir + "/sf_" + name + ".so"; }

// The default robot, as the host hands it to plugins.
const sf::RobotAbi& paper_robot() {
  static const sf::RobotAbi r(sf::load_robot_model(sf::test::kRobot), sf::test::kRobot);
  return r;
}

TEST(Loader, LoadsGoodPluginAndDescribesIt) {
  auto lib = sf::PluginLibrary::open(plugin("tgood"));
  const auto& d = lib->desc();
  EXPECT_STREQ(d.name, "tgood");
  EXPECT_STREQ(d.version, "1.2.3");
  EXPECT_EQ(d.kind, SF_KIND_STAGE);
  ASSERT_EQ(d.n_params, 7u);  // gain, fail_after, decimate, out, work_ns, phase_blocks, elsewhere_ns
  EXPECT_STREQ(d.params[0].name, "gain");
  EXPECT_STREQ(d.params[0].default_value, "2");
  EXPECT_EQ(d.abi_major, static_cast<uint32_t>(SF_ABI_MAJOR));
}

TEST(Loader, InstanceWorksAndOutlivesRegistry) {
  sf::Instance inst;
  {
    auto lib = sf::PluginLibrary::open(plugin("tgood"));
    inst = lib->create({sf::text_param("gain", "3"), sf::text_param("fail_after", "0")}, paper_robot());
  }  // the library stays loaded while inst holds it
  ASSERT_TRUE(inst);
  const auto& d = inst.get_deleter().lib->desc();
  sf_io io{};
  char buf[256];
  sf_error_sink err{buf, sizeof buf};
  ASSERT_EQ(d.io(inst.get(), &io, &err), SF_OK);
  ASSERT_EQ(io.n_inputs, 1u);
  EXPECT_STREQ(io.inputs[0], "x");
  int32_t in = 0, out = 1;
  sf_binding b{1, &in, 1, &out, 0, 0, nullptr, nullptr, 0, nullptr, nullptr, nullptr, {}};
  ASSERT_EQ(d.bind(inst.get(), &b, &err), SF_OK);
  double data[2 * 4] = {1, 2, 3, 4, 0, 0, 0, 0};
  uint64_t seq[4] = {};
  int64_t t[4] = {};
  uint32_t flags[4] = {};
  sf_block blk{4, 4, data, seq, t, flags, {}};
  ASSERT_EQ(d.process(inst.get(), &blk, &err), SF_OK);
  EXPECT_EQ(data[4], 3.0);  // y = 3 x
  EXPECT_EQ(data[7], 12.0);
}

// ABI 1.6: a plugin built with the SDK takes the host's typed value; the
// text beside it is for messages and never parsed again. Here the text is
// not a number at all, so only the typed path can give y = 3 x (and the
// text path, given the same text alone, refuses it).
TEST(Loader, ASdkPluginReadsTheHostsTypedNumberNotTheText) {
  auto lib = sf::PluginLibrary::open(plugin("tgood"));
  ASSERT_NE(lib->desc().create_typed, nullptr);
  sf::ParamValue gain = sf::text_param("gain", "three");
  gain.flags = SF_TYPED_NUMBER;
  gain.number = 3;
  sf::ParamValue fail_after = sf::text_param("fail_after", "none");
  fail_after.flags = SF_TYPED_NUMBER | SF_TYPED_INTEGER;
  fail_after.integer = 0;
  const sf::Instance inst = lib->create({gain, fail_after}, paper_robot());
  const auto& d = lib->desc();
  sf_io io{};
  char buf[256];
  sf_error_sink err{buf, sizeof buf};
  ASSERT_EQ(d.io(inst.get(), &io, &err), SF_OK);
  int32_t in = 0, out = 1;
  sf_binding b{1, &in, 1, &out, 0, 0, nullptr, nullptr, 0, nullptr, nullptr, nullptr, {}};
  ASSERT_EQ(d.bind(inst.get(), &b, &err), SF_OK);
  double data[2 * 2] = {1, 5, 0, 0};
  uint64_t seq[2] = {};
  int64_t t[2] = {};
  uint32_t flags[2] = {};
  sf_block blk{2, 2, data, seq, t, flags, {}};
  ASSERT_EQ(d.process(inst.get(), &blk, &err), SF_OK);
  EXPECT_EQ(data[2], 3.0);
  EXPECT_EQ(data[3], 15.0);
  try {
    lib->create({sf::text_param("gain", "three"), sf::text_param("fail_after", "0")}, paper_robot());
    FAIL() << "a text that is no number was read as one";
  } catch (const sf::CreateError& e) {
    EXPECT_EQ(e.key(), "gain");
    EXPECT_NE(std::string(e.what()).find("expected a number, found 'three'"), std::string::npos) << e.what();
  }
}

TEST(Loader, RefusesWrongAbiNamingFileSymbolAndVersions) {
  try {
    sf::PluginLibrary::open(plugin("twrongabi"));
    FAIL() << "loaded a plugin built for another ABI";
  } catch (const sf::LoadError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(plugin("twrongabi")), std::string::npos) << m;
    EXPECT_NE(m.find("sf_get_plugin_descriptor"), std::string::npos) << m;
    EXPECT_NE(m.find("ABI " + std::to_string(SF_ABI_MAJOR + 1) + ".7"), std::string::npos) << m;
    EXPECT_NE(m.find("expects ABI " + std::to_string(SF_ABI_MAJOR) + "." + std::to_string(SF_ABI_MINOR)),
              std::string::npos)
        << m;
  }
}

TEST(Loader, RefusesLibraryWithoutSymbol) {
  try {
    sf::PluginLibrary::open(plugin("tnosym"));
    FAIL() << "loaded a library without a descriptor";
  } catch (const sf::LoadError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(plugin("tnosym")), std::string::npos) << m;
    EXPECT_NE(m.find("symbol 'sf_get_plugin_descriptor' not found"), std::string::npos) << m;
  }
}

TEST(Loader, CreateThatThrowsBecomesAnErrorWithItsMessage) {
  auto lib = sf::PluginLibrary::open(plugin("tthrows"));
  try {
    lib->create({sf::text_param("gain", "1"), sf::text_param("fail_after", "0")}, paper_robot());
    FAIL() << "create should have failed";
  } catch (const sf::LoadError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tthrows"), std::string::npos) << m;
    EXPECT_NE(m.find("sensor calibration file missing (thrown on purpose)"), std::string::npos) << m;
  }
}

TEST(Loader, RefusesWorldWritablePluginFile) {
  const fs::path dir = fs::temp_directory_path() / ("sf_loader_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  const fs::path copy = dir / "sf_tgood.so";
  fs::copy_file(plugin("tgood"), copy, fs::copy_options::overwrite_existing);
  ::chmod(copy.c_str(), 0666);
  try {
    sf::PluginLibrary::open(copy.string());
    FAIL() << "loaded a world-writable plugin";
  } catch (const sf::LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("writable by other users"), std::string::npos) << e.what();
  }
  ::chmod(copy.c_str(), 0644);
  EXPECT_NO_THROW(sf::PluginLibrary::open(copy.string()));
  fs::remove_all(dir);
}

// A private folder tree under the temporary folder for one test.
class TrustTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("sf_trust_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(root_);
    ::chmod(root_.c_str(), 0755);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path folder(const std::string& name, mode_t mode) {
    const fs::path d = root_ / name;
    fs::create_directories(d);
    ::chmod(d.c_str(), mode);
    return d;
  }
  fs::path copy_into(const fs::path& dir, const std::string& as = "sf_tgood.so") {
    fs::copy_file(plugin("tgood"), dir / as, fs::copy_options::overwrite_existing);
    ::chmod((dir / as).c_str(), 0644);
    return dir / as;
  }
  // The refusal's message, or "" if it loaded.
  static std::string refusal(const fs::path& file) {
    try {
      sf::PluginLibrary::open(file.string());
    } catch (const sf::LoadError& e) {
      return e.what();
    }
    return "";
  }
  fs::path root_;
};

#define EXPECT_REFUSED(file, part)                                            \
  do {                                                                        \
    const std::string m_ = refusal(file);                                     \
    EXPECT_NE(m_.find(part), std::string::npos) << "message: '" << m_ << "'"; \
  } while (0)

TEST_F(TrustTest, SymlinkIntoAWorldWritableFolderIsRefused) {
  const fs::path open_dir = folder("open", 0777);
  const fs::path target = copy_into(open_dir);
  const fs::path safe = folder("safe", 0755);
  fs::create_symlink(target, safe / "sf_tgood.so");
  EXPECT_REFUSED(safe / "sf_tgood.so", "folder " + open_dir.string() + " is writable by other users (mode 0777)");
  EXPECT_REFUSED(safe / "sf_tgood.so", "resolves to it");
  ::chmod(open_dir.c_str(), 0755);
  EXPECT_EQ(refusal(safe / "sf_tgood.so"), "");  // the same link, once the folder is safe
}

TEST_F(TrustTest, GroupWritableFileOrAncestorIsRefused) {
  const fs::path top = folder("top", 0775);  // group-writable, two levels up
  const fs::path dir = folder("top/lib/plugins", 0755);
  ::chmod((root_ / "top/lib").c_str(), 0755);
  const fs::path f = copy_into(dir);
  EXPECT_REFUSED(f, "folder " + top.string() + " is writable by its group (mode 0775)");
  ::chmod(top.c_str(), 0755);
  ::chmod(f.c_str(), 0664);
  EXPECT_REFUSED(f, f.string() + " is writable by its group (mode 0664)");
  ::chmod(f.c_str(), 0644);
  EXPECT_EQ(refusal(f), "");
}

TEST_F(TrustTest, WorldWritableGrandparentWithoutStickyBitIsRefused) {
  const fs::path gp = folder("gp", 0777);
  const fs::path dir = folder("gp/a/b", 0755);
  ::chmod((root_ / "gp/a").c_str(), 0755);
  const fs::path f = copy_into(dir);
  EXPECT_REFUSED(f, "folder " + gp.string() + " is writable by other users (mode 0777)");
  ::chmod(gp.c_str(), 01777);  // sticky, as /tmp: only a file's owner may replace it
  EXPECT_EQ(refusal(f), "");
}

TEST_F(TrustTest, FileOrFolderOfAnotherUserIsRefused) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to give a file away";
  const fs::path dir = folder("theirs", 0755);
  const fs::path f = copy_into(dir);
  ASSERT_EQ(::chown(f.c_str(), 65534, 65534), 0);
  EXPECT_REFUSED(f, f.string() + " is owned by user 65534, neither root nor this user");
  ASSERT_EQ(::chown(f.c_str(), 0, 0), 0);
  ASSERT_EQ(::chown(dir.c_str(), 65534, 65534), 0);
  EXPECT_REFUSED(f, "folder " + dir.string() + " is owned by user 65534");
}

TEST_F(TrustTest, NotARegularFileIsRefusedWithoutBlocking) {
  const fs::path dir = folder("odd", 0755);
  ASSERT_EQ(::mkfifo((dir / "sf_fifo.so").c_str(), 0644), 0);
  EXPECT_REFUSED(dir / "sf_fifo.so", "not a regular file");
  fs::create_directories(dir / "sf_dir.so");
  EXPECT_REFUSED(dir / "sf_dir.so", "not a regular file");
}

TEST_F(TrustTest, TruncatedOrForeignFilesAreRefusedByName) {
  const fs::path dir = folder("cut", 0755);
  const fs::path whole = copy_into(dir);
  const auto size = fs::file_size(whole);
  // Cut at the header, in the program headers, and part-way through the
  // loadable segments: each a refusal naming the file, never a signal.
  for (const uintmax_t at :
       {uintmax_t{0}, uintmax_t{10}, uintmax_t{63}, uintmax_t{100}, size / 4, size / 2, size - 1}) {
    const fs::path cut = copy_into(dir, "sf_cut.so");
    fs::resize_file(cut, at);
    const std::string m = refusal(cut);
    EXPECT_NE(m.find(cut.string() + ": "), std::string::npos) << "cut at " << at << ": '" << m << "'";
  }
  std::ofstream(dir / "sf_text.so") << "#!/bin/sh\necho not a plugin\n";
  ::chmod((dir / "sf_text.so").c_str(), 0644);
  EXPECT_REFUSED(dir / "sf_text.so", "not a shared object");
}

TEST(Loader, RegistrySearchesEnvironmentPathAndSuggestsNames) {
  ::setenv("STRAINFLOW_PLUGIN_PATH", kDir.c_str(), 1);
  sf::PluginRegistry reg;
  ::unsetenv("STRAINFLOW_PLUGIN_PATH");
  EXPECT_EQ(reg.search_path().front(), kDir);
  EXPECT_EQ(reg.find("tgood")->desc().kind, SF_KIND_STAGE);
  try {
    reg.find("tgod");
    FAIL();
  } catch (const sf::LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'tgood'"), std::string::npos) << e.what();
  }
  bool saw_refusal = false;
  for (const auto& f : reg.discover())
    if (f.file.find("twrongabi") != std::string::npos) saw_refusal = !f.lib && !f.error.empty();
  EXPECT_TRUE(saw_refusal);
}

}  // namespace
