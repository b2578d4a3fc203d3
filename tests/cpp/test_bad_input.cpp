// Malformed and hostile scene files: the regression corpus tests/data/bad
// (made by scripts/make_bad_corpus.py), the external-reference policy, the
// GLB container check and the in-memory entry point.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "scene/gltf_loader.h"
#include "scene/gltf_loader_io.h"

namespace {

namespace fs = std::filesystem;
using sdf::gltf_io::uri_refusal;

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(BadInputCorpus, EveryFileGivesItsExpectedErrorOrWarning) {
  const std::string dir = SDF_BAD_CORPUS_DIR;
  std::ifstream f(dir + "/expected.json");
  ASSERT_TRUE(f) << "missing " << dir << "/expected.json (run scripts/make_bad_corpus.py)";
  const nlohmann::json expected = nlohmann::json::parse(f);
  ASSERT_GE(expected.size(), 60u);
  for (const auto& [name, expect] : expected.items()) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    if (expect.contains("error")) {
      try {
        sdf::load_gltf(path);
        ADD_FAILURE() << name << " loaded, expected: " << expect["error"];
      } catch (const sdf::SceneError& e) {
        const std::string what = e.what();
        EXPECT_TRUE(contains(what, path)) << what;
        EXPECT_TRUE(contains(what, expect["error"].get<std::string>())) << what;
        EXPECT_FALSE(contains(what, "\n")) << what;
        EXPECT_LT(what.size(), 700u);
        EXPECT_FALSE(e.not_found);
      }
    } else {
      sdf::Scene scene;
      ASSERT_NO_THROW(scene = sdf::load_gltf(path));
      EXPECT_GT(scene.triangle_count(), 0u);
      if (expect.contains("warning")) {
        bool found = false;
        for (const std::string& w : scene.warnings) found = found || contains(w, expect["warning"].get<std::string>());
        EXPECT_TRUE(found) << "no warning containing: " << expect["warning"];
      }
    }
  }
}

TEST(BadInputCorpus, SameErrorsFromMemory) {
  // The in-memory entry point (what the fuzzer drives) gives the same verdicts.
  const std::string dir = SDF_BAD_CORPUS_DIR;
  std::ifstream f(dir + "/expected.json");
  const nlohmann::json expected = nlohmann::json::parse(f);
  for (const auto& [name, expect] : expected.items()) {
    SCOPED_TRACE(name);
    const std::vector<uint8_t> bytes = read_bytes(dir + "/" + name);
    bool threw = false;
    try {
      sdf::load_gltf_from_memory(bytes.data(), bytes.size(), "mem:" + name, dir);
    } catch (const sdf::SceneError& e) {
      threw = true;
      EXPECT_TRUE(contains(e.what(), "mem:" + name)) << e.what();
    }
    EXPECT_EQ(threw, expect.contains("error"));
  }
}

TEST(BadInput, MissingFileIsNotFound) {
  try {
    sdf::load_gltf("/nonexistent/dir/scene.glb");
    FAIL();
  } catch (const sdf::SceneError& e) {
    EXPECT_TRUE(e.not_found);
    EXPECT_TRUE(contains(e.what(), "cannot open /nonexistent/dir/scene.glb")) << e.what();
  }
}

TEST(BadInput, UriPolicy) {
  for (const char* ok : {"a.bin", "sub/dir/a.bin", "my texture (1).png", "a..b.bin", "./a.bin", "x/.../y"})
    EXPECT_EQ(uri_refusal(ok), "") << ok;
  const std::pair<const char*, const char*> refused[] = {
      {"", "empty"},
      {"/etc/passwd", "absolute"},
      {"\\\\server\\share", "absolute"},
      {"C:/windows/x.bin", "drive letter"},
      {"http://example.com/a.bin", "URL"},
      {"file:///etc/passwd", "URL"},
      {"../a.bin", ".."},
      {"a/../../b.bin", ".."},
      {"a/..", ".."},
      {"~/a.bin", "home-directory"},
      {"$(rm -rf ~).bin", "shell"},
      {"${HOME}.bin", "shell"},
      {"`id`.bin", "shell"},
      {"a.bin;id", "shell"},
      {"a.bin|id", "shell"},
      {"a.bin&", "shell"},
      {"a>b", "shell"},
      {"*.bin", "shell"},
      {"a\nb", "control"},
  };
  for (const auto& [uri, why] : refused) EXPECT_TRUE(contains(uri_refusal(uri), why)) << uri << ": " << uri_refusal(uri);
}

// A folder with a valid external-buffer scene whose buffer is a symbolic
// link to a file outside the folder.
TEST(BadInput, SymlinkEscapeIsRefused) {
  const fs::path tmp = fs::path(SDF_TEST_TMP) / "symlink_escape";
  fs::remove_all(tmp);
  fs::create_directories(tmp / "asset");
  const std::vector<uint8_t> ok_bytes = read_bytes(std::string(SDF_BAD_CORPUS_DIR) + "/subdir/ok.bin");
  ASSERT_EQ(ok_bytes.size(), 44u);
  {
    std::ofstream(tmp / "outside.bin", std::ios::binary).write(reinterpret_cast<const char*>(ok_bytes.data()), 44);
  }
  fs::create_symlink(tmp / "outside.bin", tmp / "asset" / "link.bin");
  std::vector<uint8_t> scene = read_bytes(std::string(SDF_BAD_CORPUS_DIR) + "/uri_ok_external.gltf");
  std::string text(scene.begin(), scene.end());
  const size_t at = text.find("subdir/ok.bin");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, "link.bin");
  std::ofstream(tmp / "asset" / "scene.gltf") << text;
  try {
    sdf::load_gltf((tmp / "asset" / "scene.gltf").string());
    FAIL() << "a symbolic link out of the asset's folder was followed";
  } catch (const sdf::SceneError& e) {
    EXPECT_TRUE(contains(e.what(), "'link.bin' refused: it leaves the asset's folder")) << e.what();
  }
  // The same scene next to a real file loads.
  fs::remove(tmp / "asset" / "link.bin");
  fs::copy_file(tmp / "outside.bin", tmp / "asset" / "link.bin");
  EXPECT_NO_THROW(sdf::load_gltf((tmp / "asset" / "scene.gltf").string()));
}

TEST(BadInput, MemoryLoadWithoutBaseDirReadsNoFiles) {
  const std::vector<uint8_t> bytes = read_bytes(std::string(SDF_BAD_CORPUS_DIR) + "/uri_ok_external.gltf");
  EXPECT_NO_THROW(sdf::load_gltf_from_memory(bytes.data(), bytes.size(), "m", SDF_BAD_CORPUS_DIR));
  try {
    sdf::load_gltf_from_memory(bytes.data(), bytes.size(), "m", "");
    FAIL();
  } catch (const sdf::SceneError& e) {
    EXPECT_TRUE(contains(e.what(), "external files cannot be read for a scene loaded from memory")) << e.what();
  }
}

TEST(BadInput, RelativeScenePathResolvesAgainstItsFolder) {
  // tinygltf also looks in "./": a buffer that exists only in the current
  // directory must not be found.
  const fs::path old = fs::current_path();
  fs::current_path(SDF_BAD_CORPUS_DIR);
  EXPECT_NO_THROW(sdf::load_gltf("uri_ok_external.gltf"));
  fs::current_path(fs::path(SDF_BAD_CORPUS_DIR) / "subdir");
  try {
    sdf::load_gltf("../uri_missing_file.gltf");  // the scene's own path may use ".."
    FAIL();
  } catch (const sdf::SceneError& e) {
    EXPECT_TRUE(contains(e.what(), "no such file")) << e.what();
  }
  fs::current_path(old);
}

TEST(BadInput, GlbLayoutOverflowingChunkLengths) {
  // A BIN chunk whose length fits the file only if its 8-byte header is not
  // counted: tinygltf 2.7 alone would read 8 bytes past the end.
  std::vector<uint8_t> g(48, 0);
  const uint32_t words[] = {0x46546C67u, 2u, 48u, 8u, 0x4E4F534Au};
  std::memcpy(g.data(), words, sizeof words);
  std::memcpy(g.data() + 20, "{}      ", 8);
  const uint32_t bin[] = {20u, 0x004E4942u};  // 28 + 8 + 20 = 56 > 48, but 28 + 20 = 48
  std::memcpy(g.data() + 28, bin, sizeof bin);
  size_t length = 0;
  EXPECT_TRUE(contains(sdf::gltf_io::check_glb_layout(g.data(), g.size(), &length), "BIN chunk (20 bytes) runs past"));
  const uint32_t huge[] = {0xFFFFFFF0u};  // JSON length that overflows 32-bit arithmetic
  std::memcpy(g.data() + 12, huge, 4);
  EXPECT_TRUE(contains(sdf::gltf_io::check_glb_layout(g.data(), g.size(), &length), "JSON chunk"));
}

}  // namespace
