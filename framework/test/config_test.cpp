#include "fdi/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::fdi::test::ConfigErrorOf;
using ::fdi::test::TempDir;
using ::fdi::test::WriteText;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::string_literals;

Config Parse(const std::string& text) {
  return Config::FromText(text, "chain.ini", "/base/dir");
}

// A schema like a small model plugin's.
ParamSchema ModelSchema() {
  ParamSchema s;
  s.Add("window", 10, "samples", "Length of the averaging window").Min(0);
  s.Add("gain", 0.5, "1", "Gain of the filter").Min(0).Max(1);
  s.Add("mode", "fast", "", "How to run").Choices({"fast", "exact"});
  s.Required("residual", ParamType::kString, "", "The residual channel to judge");
  s.Add("inputs", ParamType::kList, "a b", "", "The input channels");
  s.Add("file", ParamType::kPath, "data/model.json", "", "Where the model is stored");
  s.Add("gate", ParamType::kString, "none", "", "A gate, may be given several times").Repeatable();
  s.Optional("note", ParamType::kString, "", "An optional note");
  return s;
}

// ---- FromText: syntax -------------------------------------------------------------------------

TEST(Config, FromTextParsesSectionsKeysAndValues) {
  const Config c = Parse(
      "# a comment line\n"
      "\n"
      "[run]\n"
      "seed = 3   # inline comment\n"
      "   name=first run\n"
      "[model.speed]\n"
      "plugin = mlp#no space before the hash\n"
      "hidden = 20\n");
  ASSERT_EQ(c.sections().size(), 2u);
  EXPECT_EQ(c.sections()[0].name, "run");
  EXPECT_EQ(c.sections()[1].name, "model.speed");
  const auto& run = c.sections()[0].entries;
  ASSERT_EQ(run.size(), 2u);
  EXPECT_EQ(run[0].key, "seed");
  EXPECT_EQ(run[0].value, "3");
  EXPECT_EQ(run[1].key, "name");
  EXPECT_EQ(run[1].value, "first run");
  const auto& model = c.sections()[1].entries;
  ASSERT_EQ(model.size(), 2u);
  EXPECT_EQ(model[0].key, "plugin");
  EXPECT_EQ(model[0].value, "mlp");
  EXPECT_EQ(model[1].key, "hidden");
  EXPECT_EQ(model[1].value, "20");
  EXPECT_EQ(c.name(), "chain.ini");
  EXPECT_EQ(c.base_dir(), fs::path("/base/dir"));
}

TEST(Config, FromTextKeepsEqualsSignsInValues) {
  const Config c = Parse("[a]\nexpr = x=1, y=2\n");
  EXPECT_EQ(c.Value("a", "expr"), "x=1, y=2");
}

TEST(Config, FromTextAcceptsEmptyValue) {
  const Config c = Parse("[a]\nlist =\n");
  ASSERT_NE(c.Find("a"), nullptr);
  ASSERT_EQ(c.Find("a")->entries.size(), 1u);
  EXPECT_EQ(c.Find("a")->entries[0].value, "");
}

TEST(Config, FromTextAcceptsCrLfLineEnds) {
  const Config c = Parse("[a]\r\nk = v\r\n\r\nj = w # c\r\n");
  EXPECT_EQ(c.Value("a", "k"), "v");
  EXPECT_EQ(c.Value("a", "j"), "w");
  ASSERT_EQ(c.Find("a")->entries.size(), 2u);
  EXPECT_EQ(c.Find("a")->entries[1].origin, "chain.ini:4");
}

TEST(Config, EntryOriginsNameFileAndLine) {
  const Config c = Config::FromText("# header\n[run]\nseed = 3\n\n[model.a]\n# c\nk = 1\nk = 2\n",
                                    "name.ini", "/b");
  const ConfigSection* run = c.Find("run");
  ASSERT_NE(run, nullptr);
  ASSERT_EQ(run->entries.size(), 1u);
  EXPECT_EQ(run->entries[0].origin, "name.ini:3");
  EXPECT_EQ(run->entries[0].base_dir, fs::path("/b"));
  const ConfigSection* model = c.Find("model.a");
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->entries.size(), 2u);
  EXPECT_EQ(model->entries[0].origin, "name.ini:7");
  EXPECT_EQ(model->entries[1].origin, "name.ini:8");
}

TEST(Config, SectionOriginIsItsFirstHeader) {
  const Config c = Config::FromText("\n[a]\nk = 1\n[b]\nk = 2\n[a]\nj = 3\n", "x.ini", "/b");
  EXPECT_EQ(c.Origin("a"), "x.ini:2");
  EXPECT_EQ(c.Origin("b"), "x.ini:4");
  EXPECT_EQ(c.Origin("missing"), "x.ini");
}

TEST(Config, RepeatedSectionHeaderMergesEntriesInFileOrder) {
  const Config c = Config::FromText("[a]\nk = 1\n[b]\nk = 2\n[a]\nj = 3\n", "x.ini", "/b");
  ASSERT_EQ(c.sections().size(), 2u);
  const ConfigSection* a = c.Find("a");
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->entries.size(), 2u);
  EXPECT_EQ(a->entries[0].key, "k");
  EXPECT_EQ(a->entries[1].key, "j");
  EXPECT_EQ(a->entries[1].origin, "x.ini:6");
}

TEST(Config, EmptySectionIsKept) {
  const Config c = Parse("[empty]\n[b]\nk = 1\n");
  ASSERT_NE(c.Find("empty"), nullptr);
  EXPECT_TRUE(c.Find("empty")->entries.empty());
  EXPECT_EQ(c.Find("nothing"), nullptr);
}

TEST(Config, LineWithoutEqualsIsErrorWithFileAndLine) {
  const std::string m = ConfigErrorOf([] { Parse("[a]\nk = 1\njust words\n"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:3"));
  EXPECT_THAT(m, HasSubstr("'just words'"));
  EXPECT_THAT(m, HasSubstr("key = value"));
}

TEST(Config, KeyBeforeAnySectionIsErrorWithFileAndLine) {
  const std::string m = ConfigErrorOf([] { Parse("# c\nseed = 3\n[run]\n"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:2"));
  EXPECT_THAT(m, HasSubstr("'seed'"));
  EXPECT_THAT(m, HasSubstr("before any [section]"));
}

TEST(Config, InvalidSectionNameIsErrorWithFileAndLine) {
  for (const std::string header : {"[bad name]", "[]", "[.a]", "[a.]", "[a/b]"}) {
    SCOPED_TRACE(header);
    const std::string m = ConfigErrorOf([&] { Parse("[ok]\nk = 1\n" + header + "\n"); });
    EXPECT_THAT(m, HasSubstr("chain.ini:3"));
    EXPECT_THAT(m, HasSubstr("not a valid section name"));
  }
}

TEST(Config, MissingClosingBracketIsErrorWithFileAndLine) {
  const std::string m = ConfigErrorOf([] { Parse("\n[model.a\nk = 1\n"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:2"));
  EXPECT_THAT(m, HasSubstr("'[model.a'"));
  EXPECT_THAT(m, HasSubstr("missing its ']'"));
}

TEST(Config, InvalidKeyIsErrorWithFileAndLine) {
  const std::string m = ConfigErrorOf([] { Parse("[a]\nmy key = 1\n"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:2"));
  EXPECT_THAT(m, HasSubstr("'my key'"));
  EXPECT_THAT(m, HasSubstr("not a valid key"));
}

TEST(Config, SectionHeaderWithSpacesInsideBracketsNamesTheTrimmedSection) {
  // Pass 1 trims the header ("[ model.a ]" -> "model.a") and accepts it, but Program_options keeps
  // the spaces in the prefix, so the entries land in a section " model.a " with origin "x.ini:0".
  const Config c = Config::FromText("[ model.a ]\nk = 1\n", "x.ini", "/b");
  ASSERT_EQ(c.sections().size(), 1u);
  EXPECT_EQ(c.Value("model.a", "k"), "1");
  EXPECT_EQ(c.Find("model.a")->entries[0].origin, "x.ini:2");
}

// ---- FromText: text rules and limits ----------------------------------------------------------

TEST(Config, FromTextRefusesLinesThatAreNotUtf8TextNamingFileLineAndByte) {
  struct Case {
    std::string text;
    std::string message;
  };
  const Case cases[] = {
      {"[a]\nk = 1\0 2\n"s, "chain.ini:2: the line holds a NUL byte (\\x00) at column 6."},
      {"[a]\rk = 1\r\n",
       "chain.ini:1: the line holds a carriage return (\\r) at column 4 that does not end the "
       "line (lines end in LF or CR LF)."},
      {"[a]\nk = \x1b[31mred\n",
       "chain.ini:2: the line holds the control character \\x1b at "
       "column 5."},
      {"[a]\nk = 1\x7f\n", "chain.ini:2: the line holds the control character \\x7f at column 6."},
      {"[a]\nfile = caf\xe9.csv\n",
       "chain.ini:2: the line is not valid UTF-8 at column 11 (byte \\xe9)."},
      {"# caf\xe9\n[a]\n", "chain.ini:1: the line is not valid UTF-8 at column 6 (byte \\xe9)."},
      {"[a]\n\xEF\xBB\xBFk = 1\n",
       "chain.ini:2: '\\uFEFFk' is not a valid key (letters, digits, '_', '-')."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ConfigErrorOf([&] { Parse(c.text); }), c.message) << c.message;
  }
}

TEST(Config, FromTextAcceptsAByteOrderMarkTabsAndUtf8Values) {
  const Config c = Parse("\xEF\xBB\xBF[a]\nk =\tcaf\xC3\xA9\t# \xE2\x82\xAC\n");
  EXPECT_EQ(c.Value("a", "k"), "caf\xC3\xA9");
  EXPECT_EQ(c.Find("a")->origin, "chain.ini:1");
}

TEST(Config, FromTextRefusesALineLongerThanItsLimit) {
  const std::string at = "[a]\nk = " + std::string(Config::kMaxLineBytes - 4, 'x') + "\n";
  EXPECT_EQ(Parse(at).Value("a", "k").size(), Config::kMaxLineBytes - 4);
  const std::string over = "[a]\nk = " + std::string(Config::kMaxLineBytes - 3, 'x') + "\r\n";
  EXPECT_EQ(ConfigErrorOf([&] { Parse(over); }),
            "chain.ini:2: the line is longer than 64 KiB, the longest line a config may have.");
}

TEST(Config, FromTextRefusesMoreSectionsThanItsLimit) {
  std::string text;
  for (std::size_t i = 0; i < Config::kMaxSections; ++i) text += "[s" + std::to_string(i) + "]\n";
  EXPECT_EQ(Parse(text + "[s0]\n").sections().size(), Config::kMaxSections);
  EXPECT_EQ(ConfigErrorOf([&] { Parse(text + "[one.more]\n"); }),
            "chain.ini:1001: [one.more] is a section beyond the 1000 a config file may have; split "
            "it in two (`[config] include`).");
}

TEST(Config, FromTextRefusesMoreKeysInASectionThanItsLimit) {
  std::string text = "[a]\n";
  for (std::size_t i = 0; i < Config::kMaxKeysPerSection; ++i) text += "k = 1\n";
  EXPECT_EQ(Parse(text + "[b]\nk = 1\n").Find("a")->entries.size(), Config::kMaxKeysPerSection);
  EXPECT_EQ(ConfigErrorOf([&] { Parse(text + "[b]\n[a]\nk = 1\n"); }),
            "chain.ini:10004: [a] has more than 10000 keys, the most a section may have.");
}

TEST(Config, FromTextRefusesMoreKeysThanItsLimit) {
  std::string text;
  for (std::size_t s = 0; s < Config::kMaxKeys / Config::kMaxKeysPerSection; ++s) {
    text += "[s" + std::to_string(s) + "]\n";
    for (std::size_t i = 0; i < Config::kMaxKeysPerSection; ++i) text += "k=1\n";
  }
  const std::string message = ConfigErrorOf([&] { Parse(text + "[last]\nk = 1\n"); });
  EXPECT_EQ(message,
            "chain.ini:100012: the config has more than 100000 keys, the most a config "
            "file may have.");
}

TEST(Config, FromFileAndIncludeRefuseAFileLargerThanTheLimit) {
  TempDir dir;
  std::string text = "[a]\n";
  while (text.size() <= Config::kMaxFileBytes) text += "# " + std::string(1000, 'x') + "\n";
  WriteText(dir / "big.ini", text);
  const std::string big = (dir / "big.ini").string();
  EXPECT_EQ(ConfigErrorOf([&] { Config::FromFile(dir / "big.ini"); }),
            "Cannot read the config file '" + big + "': '" + big +
                "' is larger than 16 MiB, the most fdi reads of such a file.");
  WriteText(dir / "top.ini", "[config]\ninclude = big.ini\n");
  EXPECT_THAT(ConfigErrorOf([&] { Config::FromFile(dir / "top.ini"); }),
              HasSubstr("top.ini:2: [config] include = 'big.ini': cannot read '" + big + "': '" +
                        big + "' is larger than 16 MiB"));
}

TEST(Config, OverrideAndAddRefuseWhatAnIniLineCouldNotHold) {
  Config c = Parse("[run]\n");
  EXPECT_EQ(ConfigErrorOf([&] { c.Override("run.seed=1\0"s); }),
            "--set run.seed=1\\x00: the value holds a NUL byte (\\x00) at column 11.");
  EXPECT_EQ(ConfigErrorOf([&] { c.Override("run.seed=1\n2"); }),
            "--set run.seed=1\\n2: the value holds the control character \\n at column 11.");
  EXPECT_EQ(ConfigErrorOf([&] {
              c.Override("run.seed=" + std::string(Config::kMaxLineBytes, '1'));
            }).substr(0, 40),
            "--set run.seed=" + std::string(25, '1'));
  EXPECT_THAT(
      ConfigErrorOf([&] { c.Override("run.seed=" + std::string(Config::kMaxLineBytes, '1')); }),
      HasSubstr("...: the value is longer than 64 KiB, the longest line a config may have."));
  Config code("code", "/b");
  EXPECT_EQ(ConfigErrorOf([&] { code.Add("run", "seed", "\t1\x01"); }),
            "code:run.seed: the value holds the control character \\x01 at column 3.");
  EXPECT_EQ(ConfigErrorOf([&] { code.Add("r\x01n", "seed", "1"); }),
            "code:r\\x01n.seed: 'r\\x01n' is not a valid section name (letters, digits, '_', '-' "
            "and '.').");
}

TEST(Config, ResolveShowsALongBadValueCut) {
  const Config c = Parse("[m]\nresidual = r\nwindow = " + std::string(1000, '9') + "x\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "m", ModelSchema(), "p"); });
  EXPECT_EQ(m, "chain.ini:3: [m] (plugin p) key 'window' = '" + std::string(200, '9') +
                   "...' is not valid: expected an integer >= 0.");
}

// ---- FromFile -------------------------------------------------------------------------------

TEST(Config, FromFileNamesTheFileAndTakesItsFolderAsBase) {
  TempDir dir;
  fs::create_directories(dir / "conf");
  const fs::path file = dir / "conf/chain.ini";
  WriteText(file, "[run]\n\nseed = 7\n");
  const Config c = Config::FromFile(file);
  EXPECT_EQ(c.name(), file.string());
  EXPECT_EQ(c.base_dir(), dir / "conf");
  EXPECT_EQ(c.Value("run", "seed"), "7");
  ASSERT_EQ(c.Find("run")->entries.size(), 1u);
  EXPECT_EQ(c.Find("run")->entries[0].origin, file.string() + ":3");
}

TEST(Config, FromFileOfMissingFileIsConfigErrorNamingIt) {
  TempDir dir;
  const fs::path file = dir / "absent.ini";
  const std::string m = ConfigErrorOf([&] { Config::FromFile(file); });
  EXPECT_THAT(m, HasSubstr(file.string()));
}

// ---- [config] include and drop ----------------------------------------------------------------

TEST(Config, IncludeMergesKeyByKeyKeepingEachFilesFolder) {
  TempDir dir;
  fs::create_directories(dir / "base");
  fs::create_directories(dir / "mine");
  WriteText(dir / "base/chain.ini",
            "[model.speed]\nplugin = mlp\nhidden = 10\nfile = models/m.json\ninputs = a\n"
            "[threshold.speed]\nplugin = lemma1_threshold\n[test.speed]\nthreshold = x\n"
            "[data.a]\nscenario = s1.ini\nscenario = s2.ini\n");
  WriteText(dir / "mine/bench.ini",
            "[config]\ninclude = ../base/chain.ini\ndrop = threshold.speed test.speed\n"
            "[model.speed]\nhidden = 12\n[data.a]\nscenario = t.ini\n"
            "[detector.fixed]\nplugin = fixed_threshold\n");
  const Config c = Config::FromFile(dir / "mine/bench.ini");
  EXPECT_EQ(c.Find("config"), nullptr);
  EXPECT_EQ(c.Find("threshold.speed"), nullptr);
  EXPECT_EQ(c.Find("test.speed"), nullptr);
  EXPECT_EQ(c.Value("model.speed", "plugin"), "mlp");
  EXPECT_EQ(c.Value("model.speed", "hidden"), "12");
  EXPECT_EQ(c.Value("detector.fixed", "plugin"), "fixed_threshold");
  // Relative paths stay relative to the file that wrote them; origins name it.
  const ConfigSection* model = c.Find("model.speed");
  ASSERT_NE(model, nullptr);
  int hidden = 0;
  for (const auto& e : model->entries) {
    if (e.key == "file") {
      EXPECT_EQ(e.base_dir, (dir / "base").lexically_normal());
      EXPECT_EQ(e.origin, (dir / "base/chain.ini").lexically_normal().string() + ":4");
    }
    if (e.key == "hidden") {
      ++hidden;
      EXPECT_EQ(e.base_dir, dir / "mine");
      EXPECT_EQ(e.origin, (dir / "mine/bench.ini").string() + ":5");
    }
  }
  EXPECT_EQ(hidden, 1);
  // A repeatable key is replaced as a whole.
  const ConfigSection* data = c.Find("data.a");
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(data->entries.size(), 1u);
  EXPECT_EQ(data->entries[0].value, "t.ini");
  // Included sections keep their order; new ones follow.
  std::vector<std::string> names;
  for (const auto& section : c.sections()) names.push_back(section.name);
  EXPECT_THAT(names, ElementsAre("model.speed", "data.a", "detector.fixed"));
}

TEST(Config, IncludeNestsAndItsErrorsNameFileLineAndValue) {
  TempDir dir;
  WriteText(dir / "a.ini", "[run]\nseed = 1\ngrace = 5\n");
  WriteText(dir / "b.ini", "[config]\ninclude = a.ini\n[run]\nseed = 2\n");
  WriteText(dir / "c.ini", "[config]\ninclude = b.ini\n[run]\ngrace = 9\n");
  const Config c = Config::FromFile(dir / "c.ini");
  EXPECT_EQ(c.Value("run", "seed"), "2");
  EXPECT_EQ(c.Value("run", "grace"), "9");

  WriteText(dir / "missing.ini", "[config]\ninclude = nowhere.ini\n");
  std::string m = ConfigErrorOf([&] { Config::FromFile(dir / "missing.ini"); });
  EXPECT_THAT(m, HasSubstr("missing.ini:2"));
  EXPECT_THAT(m, HasSubstr("nowhere.ini"));

  WriteText(dir / "self.ini", "[config]\ninclude = self.ini\n");
  m = ConfigErrorOf([&] { Config::FromFile(dir / "self.ini"); });
  EXPECT_THAT(m, HasSubstr("nested includes"));

  WriteText(dir / "drop.ini", "[config]\ninclude = a.ini\ndrop = run model.x\n");
  m = ConfigErrorOf([&] { Config::FromFile(dir / "drop.ini"); });
  EXPECT_THAT(m, HasSubstr("drop.ini:3"));
  EXPECT_THAT(m, HasSubstr("[model.x]"));

  WriteText(dir / "key.ini", "[config]\ninclude = a.ini\nextends = a.ini\n");
  m = ConfigErrorOf([&] { Config::FromFile(dir / "key.ini"); });
  EXPECT_THAT(m, HasSubstr("key.ini:3"));
  EXPECT_THAT(m, HasSubstr("'extends'"));

  WriteText(dir / "lone.ini", "[config]\ndrop = run\n");
  m = ConfigErrorOf([&] { Config::FromFile(dir / "lone.ini"); });
  EXPECT_THAT(m, HasSubstr("needs 'include"));
}

// ---- Override -------------------------------------------------------------------------------

TEST(Config, OverrideReplacesExistingValue) {
  Config c = Parse("[model.speed]\nhidden = 20\nother = 1\n");
  c.Override("model.speed.hidden = 30 ");
  EXPECT_EQ(c.Value("model.speed", "hidden"), "30");
  const ConfigSection* s = c.Find("model.speed");
  ASSERT_NE(s, nullptr);
  int count = 0;
  for (const auto& e : s->entries) {
    if (e.key == "hidden") {
      ++count;
      EXPECT_EQ(e.origin, "--set model.speed.hidden = 30 ");
      EXPECT_EQ(e.base_dir, fs::current_path());
    }
  }
  EXPECT_EQ(count, 1);
  EXPECT_EQ(c.Value("model.speed", "other"), "1");
}

TEST(Config, OverrideCreatesMissingSection) {
  Config c = Parse("[run]\nseed = 1\n");
  c.Override("threshold.speed.k=4");
  const ConfigSection* s = c.Find("threshold.speed");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->origin, "--set threshold.speed.k=4");
  ASSERT_EQ(s->entries.size(), 1u);
  EXPECT_EQ(s->entries[0].key, "k");
  EXPECT_EQ(s->entries[0].value, "4");
  EXPECT_EQ(c.Origin("threshold.speed"), "--set threshold.speed.k=4");
  EXPECT_EQ(c.sections().back().name, "threshold.speed");
}

TEST(Config, OverrideReplacesAllValuesOfRepeatableKey) {
  Config c = Parse("[a]\nresidual = r\ngate = x\ngate = y\n");
  c.Override("a.gate=z");
  const ParamSchema schema = ModelSchema();
  const Params p = Resolve(c, "a", schema, "");
  EXPECT_THAT(p.GetAll("gate"), ElementsAre("z"));
}

TEST(Config, OverrideRejectsKeyWithoutSection) {
  Config c = Parse("[run]\n");
  const std::string m = ConfigErrorOf([&] { c.Override("nodot=1"); });
  EXPECT_THAT(m, HasSubstr("--set nodot=1"));
  EXPECT_THAT(m, HasSubstr("'nodot' is not section.key"));
}

TEST(Config, OverrideRejectsAssignmentWithoutEquals) {
  Config c = Parse("[run]\n");
  const std::string m = ConfigErrorOf([&] { c.Override("a.b"); });
  EXPECT_THAT(m, HasSubstr("--set a.b"));
  EXPECT_THAT(m, HasSubstr("expected section.key=value"));
}

TEST(Config, OverrideRejectsInvalidSectionOrKey) {
  Config c = Parse("[run]\n");
  EXPECT_THAT(ConfigErrorOf([&] { c.Override(".k=1"); }), HasSubstr("not section.key"));
  EXPECT_THAT(ConfigErrorOf([&] { c.Override("a.=1"); }), HasSubstr("not section.key"));
  EXPECT_THAT(ConfigErrorOf([&] { c.Override("a b.k=1"); }), HasSubstr("not section.key"));
  EXPECT_EQ(c.sections().size(), 1u);
}

// ---- Value, Find, SectionsWithPrefix ----------------------------------------------------------

TEST(Config, ValueReturnsTheLastValue) {
  const Config c = Parse("[a]\nk = 1\nj = 5\nk = 2\n");
  EXPECT_EQ(c.Value("a", "k"), "2");
  EXPECT_EQ(c.Value("a", "j"), "5");
}

TEST(Config, ValueOfMissingKeyOrSectionIsEmpty) {
  const Config c = Parse("[a]\nk = 1\n");
  EXPECT_EQ(c.Value("a", "missing"), "");
  EXPECT_EQ(c.Value("b", "k"), "");
}

TEST(Config, SectionsWithPrefixMatchesExactPrefixInFileOrder) {
  const Config c =
      Parse("[model.b]\n[models.b]\n[model]\n[run]\n[model.a]\n[xmodel.c]\n[model.a.deep]\n");
  EXPECT_THAT(c.SectionsWithPrefix("model"), ElementsAre("model.b", "model.a", "model.a.deep"));
  EXPECT_THAT(c.SectionsWithPrefix("models"), ElementsAre("models.b"));
  EXPECT_TRUE(c.SectionsWithPrefix("mode").empty());
  EXPECT_TRUE(c.SectionsWithPrefix("run").empty());
}

// ---- Resolve --------------------------------------------------------------------------------

TEST(Config, ResolveFillsDefaults) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[model.a]\nplugin = mlp\nresidual = r\n");
  const Params p = Resolve(c, "model.a", schema, "mlp");
  EXPECT_EQ(p.section(), "model.a");
  EXPECT_EQ(p.plugin(), "mlp");
  EXPECT_EQ(p.GetInt("window"), 10);
  EXPECT_EQ(p.GetDouble("gain"), 0.5);
  EXPECT_EQ(p.GetString("mode"), "fast");
  EXPECT_EQ(p.GetString("residual"), "r");
  EXPECT_THAT(p.GetList("inputs"), ElementsAre("a", "b"));
  EXPECT_EQ(p.GetPath("file"), fs::path("/base/dir/data/model.json"));
  EXPECT_THAT(p.GetAll("gate"), ElementsAre("none"));
  EXPECT_FALSE(p.Has("note"));
  EXPECT_FALSE(p.values().contains("plugin"));
}

TEST(Config, ResolveOfAbsentSectionUsesDefaults) {
  ParamSchema schema;
  schema.Add("seed", 1, "", "Seed");
  const Config c = Parse("[other]\n");
  const Params p = Resolve(c, "run", schema, "");
  EXPECT_EQ(p.GetInt("seed"), 1);
  EXPECT_EQ(p.section(), "run");
}

TEST(Config, ResolveUnknownKeySuggestsNearest) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[model.a]\nplugin = mlp\nresidual = r\nwindw = 3\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "model.a", schema, "mlp"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:4"));
  EXPECT_THAT(m, HasSubstr("[model.a]"));
  EXPECT_THAT(m, HasSubstr("plugin mlp"));
  EXPECT_THAT(m, HasSubstr("no key 'windw'"));
  EXPECT_THAT(m, HasSubstr("did you mean 'window'?"));
}

TEST(Config, ResolveUnknownKeyWithoutCloseMatchListsKeys) {
  ParamSchema schema;
  schema.Add("window", 10, "", "Window");
  schema.Add("gain", 0.5, "", "Gain");
  const Config c = Parse("[model.a]\nplugin = mlp\nzzzzzzzz = 3\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "model.a", schema, "mlp"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:3"));
  EXPECT_THAT(m, HasSubstr("[model.a]"));
  EXPECT_THAT(m, HasSubstr("no key 'zzzzzzzz'"));
  EXPECT_THAT(m, Not(HasSubstr("did you mean")));
  EXPECT_THAT(m, HasSubstr("plugin window gain"));
}

TEST(Config, ResolveBadValueNamesKeyValueAndExpectation) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[model.a]\nresidual = r\n\nwindow = -1\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "model.a", schema, "mlp"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:4"));
  EXPECT_THAT(m, HasSubstr("[model.a]"));
  EXPECT_THAT(m, HasSubstr("'window'"));
  EXPECT_THAT(m, HasSubstr("'-1'"));
  EXPECT_THAT(m, HasSubstr("expected an integer >= 0"));
}

TEST(Config, ResolveNonNumberNamesExpectedNumber) {
  ParamSchema schema;
  schema.Add("k", 4.0, "1", "Factor").Min(0);
  const Config c = Parse("[threshold.a]\nk = four\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "threshold.a", schema, "band"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:2"));
  EXPECT_THAT(m, HasSubstr("'k' = 'four'"));
  EXPECT_THAT(m, HasSubstr("expected a number >= 0"));
}

TEST(Config, ResolveDuplicateKeyNamesBothOrigins) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[model.a]\nresidual = r\nwindow = 1\n# c\nwindow = 2\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "model.a", schema, "mlp"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:5"));
  EXPECT_THAT(m, HasSubstr("chain.ini:3"));
  EXPECT_THAT(m, HasSubstr("'window' twice"));
}

TEST(Config, ResolveCollectsRepeatableKeysInOrder) {
  const ParamSchema schema = ModelSchema();
  const Config c =
      Parse("[model.a]\nresidual = r\ngate = g3\ngate = g1\n[x]\n[model.a]\ngate = g2\n");
  const Params p = Resolve(c, "model.a", schema, "mlp");
  EXPECT_THAT(p.GetAll("gate"), ElementsAre("g3", "g1", "g2"));
  EXPECT_EQ(p.GetString("gate"), "g2");
}

TEST(Config, ResolveMissingRequiredKeyNamesKeyAndHelp) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[run]\n\n[model.a]\nplugin = mlp\n");
  const std::string m = ConfigErrorOf([&] { Resolve(c, "model.a", schema, "mlp"); });
  EXPECT_THAT(m, HasSubstr("chain.ini:3"));
  EXPECT_THAT(m, HasSubstr("[model.a]"));
  EXPECT_THAT(m, HasSubstr("needs key 'residual'"));
  EXPECT_THAT(m, HasSubstr("The residual channel to judge"));
}

TEST(Config, ResolveEnforcesChoices) {
  const ParamSchema schema = ModelSchema();
  const Config ok = Parse("[m]\nresidual = r\nmode = exact\n");
  EXPECT_EQ(Resolve(ok, "m", schema, "").GetString("mode"), "exact");
  const Config bad = Parse("[m]\nresidual = r\nmode = slow\n");
  const std::string m = ConfigErrorOf([&] { Resolve(bad, "m", schema, ""); });
  EXPECT_THAT(m, HasSubstr("chain.ini:3"));
  EXPECT_THAT(m, HasSubstr("'mode' = 'slow'"));
  EXPECT_THAT(m, HasSubstr("one of:"));
  EXPECT_THAT(m, HasSubstr("fast"));
  EXPECT_THAT(m, HasSubstr("exact"));
}

TEST(Config, ResolveSkipsFrameworkKeys) {
  ParamSchema schema;
  schema.Add("k", 1.0, "", "K");
  const Config c = Parse("[test.a]\nplugin = x\nrole = y\nk = 2\n");
  const Params p = Resolve(c, "test.a", schema, "", {"plugin", "role"});
  EXPECT_EQ(p.GetDouble("k"), 2.0);
  EXPECT_EQ(p.values().size(), 1u);
  EXPECT_THAT(ConfigErrorOf([&] { Resolve(c, "test.a", schema, ""); }), HasSubstr("no key 'role'"));
}

TEST(Config, ResolvePathAgainstTheConfigFolder) {
  TempDir dir;
  fs::create_directories(dir / "conf");
  const fs::path file = dir / "conf/chain.ini";
  WriteText(file, "[model.a]\nresidual = r\nfile = ../data/./sub/../model.json\n");
  const Config c = Config::FromFile(file);
  const ParamSchema schema = ModelSchema();
  const fs::path p = Resolve(c, "model.a", schema, "mlp").GetPath("file");
  EXPECT_TRUE(p.is_absolute());
  EXPECT_EQ(p, dir.path() / "data" / "model.json");
  EXPECT_EQ(p, p.lexically_normal());
}

TEST(Config, ResolveKeepsAbsolutePath) {
  const Config c = Parse("[m]\nresidual = r\nfile = /elsewhere/x//y.json\n");
  const ParamSchema schema = ModelSchema();
  EXPECT_EQ(Resolve(c, "m", schema, "").GetPath("file"), fs::path("/elsewhere/x/y.json"));
}

TEST(Config, ResolveSetPathAgainstCurrentDirectory) {
  Config c = Parse("[m]\nresidual = r\nfile = from_file.json\n");
  c.Override("m.file=out/../other.json");
  const ParamSchema schema = ModelSchema();
  const fs::path p = Resolve(c, "m", schema, "").GetPath("file");
  EXPECT_TRUE(p.is_absolute());
  EXPECT_EQ(p, fs::current_path() / "other.json");
}

TEST(Config, ResolveOptionalKeySetIsHas) {
  const ParamSchema schema = ModelSchema();
  const Config c = Parse("[m]\nresidual = r\nnote = hello\n");
  const Params p = Resolve(c, "m", schema, "");
  ASSERT_TRUE(p.Has("note"));
  EXPECT_EQ(p.GetString("note"), "hello");
}

// ---- ToIni ----------------------------------------------------------------------------------

TEST(Config, ToIniWritesSectionsPluginAndKeys) {
  ParamSchema schema;
  schema.Add("b", 2, "", "B");
  schema.Add("a", ParamType::kList, "x y", "", "A").Repeatable();
  const Config c = Parse("[m]\na = p q\na = r\n[run]\n");
  const std::string text = ToIni({Resolve(c, "m", schema, "mlp"), Resolve(c, "run", schema, "")});
  EXPECT_EQ(text,
            "[m]\nplugin = mlp\na = p q\na = r\nb = 2\n"
            "\n[run]\na = x y\nb = 2\n");
}

TEST(Config, ToIniRoundTripsThroughFromTextAndResolve) {
  const ParamSchema schema = ModelSchema();
  ParamSchema numbers;
  numbers.Add("x", 0.0, "", "X");
  numbers.Add("n", 0, "", "N");
  numbers.Add("flag", false, "", "Flag");

  std::mt19937_64 rng(20240611);
  for (int round = 0; round < 50; ++round) {
    // A random finite double, given in its shortest form, must come back bit for bit.
    double x = 0.0;
    do {
      x = std::bit_cast<double>(rng());
    } while (!std::isfinite(x));
    const auto n = static_cast<std::int64_t>(rng());
    const bool flag = (rng() & 1U) != 0;
    const std::string text = "[model.a]\nplugin = mlp\nresidual = r" + std::to_string(round) +
                             "\nwindow = 7\ngate = g1\ngate = g2\nfile = sub/m.json\n"
                             "inputs = U_m[-25]   Y_m\n"
                             "[run]\nx = " +
                             parse::Format(x) + "\nn = " + std::to_string(n) +
                             "\nflag = " + (flag ? "on" : "no") + "\n";
    const Config first = Config::FromText(text, "a.ini", "/root/conf");
    const std::vector<Params> resolved = {Resolve(first, "model.a", schema, "mlp"),
                                          Resolve(first, "run", numbers, "")};
    const std::string ini = ToIni(resolved);
    // Read back from another folder: resolved paths are absolute and must not move.
    const Config second = Config::FromText(ini, "resolved.ini", "/somewhere/else");
    const Params model = Resolve(second, "model.a", schema, second.Value("model.a", "plugin"));
    const Params run = Resolve(second, "run", numbers, "");
    EXPECT_EQ(model.values(), resolved[0].values());
    EXPECT_EQ(model.plugin(), "mlp");
    EXPECT_EQ(run.values(), resolved[1].values());
    EXPECT_EQ(std::bit_cast<std::uint64_t>(run.GetDouble("x")), std::bit_cast<std::uint64_t>(x));
    EXPECT_EQ(run.GetInt("n"), n);
    EXPECT_EQ(run.GetBool("flag"), flag);
    EXPECT_EQ(model.GetPath("file"), fs::path("/root/conf/sub/m.json"));
    EXPECT_THAT(model.GetAll("gate"), ElementsAre("g1", "g2"));
  }
}

TEST(Config, ToIniRoundTripsEmptyPathDefault) {
  // Resolve leaves an empty kPath default empty (config.cpp:242), ToIni writes `file = `, and
  // reading that back is rejected by ParamSpec::Check ("expected a file path").
  ParamSchema schema;
  schema.Add("file", ParamType::kPath, "", "", "An optional file");
  const Config c = Parse("[m]\n");
  const Params p = Resolve(c, "m", schema, "");
  const Config again = Config::FromText(ToIni({p}), "resolved.ini", "/b");
  EXPECT_EQ(Resolve(again, "m", schema, "").values(), p.values());
}

TEST(Config, OverrideRefusesAHashWhichTheSavedConfigCouldNotHold) {
  // '#' starts a comment in an INI file, so the resolved config could not carry the value.
  Config c = Parse("[run]\n");
  try {
    c.Override("run.title=run#3");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--set run.title=run#3: a value cannot hold '#'"));
  }
}

}  // namespace
}  // namespace fdi
