#include "config/config.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config/config_io.h"
#include "config/resume.h"

namespace navrl {
namespace {

using config::ConfigError;

// Expects `fn` to throw ConfigError whose message contains every one of `parts`.
template <class Fn>
void expect_config_error(Fn fn, std::initializer_list<const char*> parts) {
  try {
    fn();
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    for (const char* p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

std::string temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / (name + std::to_string(getpid()));
  std::ofstream(path) << text;
  return path.string();
}

ConfigSources from_files(std::initializer_list<std::string> f) {
  ConfigSources src;
  src.files = f;
  return src;
}

ConfigSources sets(std::initializer_list<std::string> s) {
  ConfigSources src;
  src.overrides = s;
  return src;
}

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE"); }
};

TEST_F(ConfigTest, DefaultsAreValid) {
  const Config c = load_config({});
  EXPECT_EQ(c.run.run_id, "navrl");
  EXPECT_EQ(c.dds.profile, "local");
  EXPECT_EQ(c.dds.experience_writer_depth, 64);
}

TEST_F(ConfigTest, OverrideSetsNestedKey) {
  const Config c = load_config(sets({"dds.domain_id=7", "run.run_id=exp-1", "run.seed=42"}));
  EXPECT_EQ(c.dds.domain_id, 7);
  EXPECT_EQ(c.run.run_id, "exp-1");
  EXPECT_EQ(c.run.seed, 42);
}

TEST_F(ConfigTest, LaterSourcesWin) {
  ConfigSources src;
  src.files = {temp_file("a.yaml", "dds:\n  domain_id: 3\n  heartbeat_period_ms: 50\n"),
               temp_file("b.yaml", "dds:\n  domain_id: 4\n")};
  src.overrides = {"dds.domain_id=5"};
  const Config c = load_config(src);
  EXPECT_EQ(c.dds.domain_id, 5);             // --set beats files
  EXPECT_EQ(c.dds.heartbeat_period_ms, 50);  // untouched by later sources
}

TEST_F(ConfigTest, UnknownKeyInFileNamesKeyAndKnownKeys) {
  const auto f = temp_file("unknown.yaml", "dds:\n  domian_id: 3\n");
  expect_config_error([&] { load_config(from_files({f})); },
                      {"unknown key 'dds.domian_id'", "domain_id", f.c_str()});
}

TEST_F(ConfigTest, UnknownSectionIsAnError) {
  expect_config_error(
      [] {
        config::Fields f;
        Config c;
        c.describe(f);
        config::apply_yaml_text("ppo_typo:\n  lr: 1\n", "test", f);
      },
      {"unknown key 'ppo_typo'", "run, dds"});
}

TEST_F(ConfigTest, UnknownKeyInOverride) {
  expect_config_error([] { load_config(sets({"run.sed=3"})); },
                      {"--set run.sed=3", "unknown key 'run.sed'", "seed"});
}

TEST_F(ConfigTest, WrongTypeNamesValueAndExpectation) {
  expect_config_error([] { load_config(sets({"dds.domain_id=three"})); },
                      {"'dds.domain_id'", "'three'", "wrong type", "an integer in [0, 232]"});
  expect_config_error([] { load_config(sets({"dds.domain_id=1.5"})); }, {"wrong type"});
  const auto f = temp_file("list.yaml", "dds:\n  domain_id: [1, 2]\n");
  expect_config_error([&] { load_config(from_files({f})); }, {"got a list"});
}

TEST_F(ConfigTest, OutOfRangeNamesAllowedRange) {
  expect_config_error([] { load_config(sets({"dds.domain_id=233"})); },
                      {"'dds.domain_id'", "'233'", "out of range", "[0, 232]"});
  expect_config_error([] { load_config(sets({"dds.heartbeat_period_ms=0"})); },
                      {"out of range", "[10, 60000]"});
}

TEST_F(ConfigTest, ChoiceOutsideListIsRejected) {
  expect_config_error([] { load_config(sets({"dds.profile=fast"})); },
                      {"'fast'", "local, multihost, builtin, or a file path"});
}

TEST_F(ConfigTest, MissingProfileFileIsRejected) {
  expect_config_error([] { load_config(sets({"dds.profile=/nonexistent/p.xml"})); },
                      {"/nonexistent/p.xml", "does not exist"});
}

TEST_F(ConfigTest, SectionGivenAScalar) {
  expect_config_error([] { load_config(sets({"dds=3"})); }, {"'dds' is a section"});
  const auto f = temp_file("sec.yaml", "dds: 3\n");
  expect_config_error([&] { load_config(from_files({f})); }, {"'dds' is a section"});
}

TEST_F(ConfigTest, MalformedInputs) {
  expect_config_error([] { load_config(sets({"dds.domain_id"})); }, {"expected key.path=value"});
  expect_config_error([] { load_config(sets({"dds.domain_id="})); }, {"no value given"});
  const auto bad = temp_file("bad.yaml", "dds: {domain_id: 3\n");
  expect_config_error([&] { load_config(from_files({bad})); }, {"not valid YAML"});
  expect_config_error([] { load_config(from_files({"/nonexistent.yaml"})); },
                      {"cannot open config file '/nonexistent.yaml'"});
  const auto top = temp_file("top.yaml", "- 1\n- 2\n");
  expect_config_error([&] { load_config(from_files({top})); }, {"top level"});
}

TEST_F(ConfigTest, TaskFidelityDefaults) {
  // Issue 13: one action limit (the thesis' clipped 1 m/s), the airframe box, the thesis'
  // 0.2 m margin from its surface, obstacles up to the ceiling at every level.
  const Config c = load_config({});
  EXPECT_EQ(c.sim.u_max_mps, 1.0);
  EXPECT_EQ(c.sim.body_length_m, 0.5);
  EXPECT_EQ(c.sim.body_width_m, 0.5);
  EXPECT_EQ(c.sim.body_height_m, 0.15);
  EXPECT_EQ(c.sim.collision_margin_m, 0.2);
  EXPECT_EQ(c.sim.obstacle_height, "auto");
  EXPECT_EQ(*parse_level_obstacle_heights(c.sim.level_obstacle_height),
            std::vector<std::string>(8, "ceiling"));
}

TEST_F(ConfigTest, LevelObstacleHeightsAreOneOrEightKnownValues) {
  EXPECT_EQ(*parse_level_obstacle_heights("asset"), std::vector<std::string>(8, "asset"));
  const auto mixed =
      parse_level_obstacle_heights("asset, asset,asset,ceiling,ceiling,ceiling,ceiling,ceiling");
  ASSERT_TRUE(mixed);
  EXPECT_EQ((*mixed)[1], "asset");
  EXPECT_EQ((*mixed)[3], "ceiling");
  EXPECT_FALSE(parse_level_obstacle_heights("asset,ceiling"));  // neither 1 nor 8
  EXPECT_FALSE(parse_level_obstacle_heights("roof"));
  EXPECT_FALSE(parse_level_obstacle_heights(""));
  expect_config_error([] { load_config(sets({"sim.level_obstacle_height=asset,roof"})); },
                      {"'sim.level_obstacle_height'", "asset,roof", "8 times"});
  expect_config_error([] { load_config(sets({"sim.obstacle_height=roof"})); },
                      {"'sim.obstacle_height'", "auto, asset, ceiling"});
  expect_config_error([] { load_config(sets({"sim.world_check_resolution_m=0.01"})); },
                      {"'sim.world_check_resolution_m'", "0 (off)"});
  EXPECT_EQ(load_config(sets({"sim.world_check_resolution_m=0"})).sim.world_check_resolution_m, 0);
}

TEST_F(ConfigTest, CrossFieldChecks) {
  expect_config_error([] { load_config(sets({"run.run_id=has space"})); }, {"'run.run_id'"});
  expect_config_error([] { load_config(sets({"dds.discovery=hostonly"})); }, {"host:port"});
  expect_config_error([] { load_config(sets({"dds.experience_reader_depth=8"})); },
                      {"experience_reader_depth", ">= dds.experience_writer_depth"});
  EXPECT_EQ(load_config(sets({"dds.discovery=10.0.0.2:11811"})).dds.discovery, "10.0.0.2:11811");
}

TEST_F(ConfigTest, BooleansAndQuotedStrings) {
  config::Fields f;
  struct S {
    bool flag = false;
    std::string name;
    double x = 0;
    void describe(config::Fields& fs) {
      fs.add("flag", flag, "");
      fs.add("name", name, config::any(), "");
      fs.add("x", x, config::range(-1, 1), "");
    }
  } s;
  f.section("s", s);
  config::apply_override("s.flag=true", f);
  config::apply_override("s.name='a b'", f);
  config::apply_override("s.x=-0.25", f);
  EXPECT_TRUE(s.flag);
  EXPECT_EQ(s.name, "a b");
  EXPECT_DOUBLE_EQ(s.x, -0.25);
  EXPECT_THROW(config::apply_override("s.flag=maybe", f), ConfigError);
  EXPECT_THROW(config::apply_override("s.x=nan", f), ConfigError);
  EXPECT_THROW(config::apply_override("s.x=2", f), ConfigError);
}

TEST_F(ConfigTest, DefaultsRoundTripThroughYaml) {
  const Config defaults = load_config({});
  const std::string yaml = to_yaml(defaults);
  const auto path = temp_file("roundtrip.yaml", yaml);
  const Config reloaded = load_config(from_files({path}));
  EXPECT_EQ(to_yaml(reloaded), yaml);
}

TEST_F(ConfigTest, ChangedValuesRoundTripThroughSavedFile) {
  const Config changed = load_config(sets({"run.run_id=rt", "dds.domain_id=9", "run.seed=123"}));
  const auto path = (std::filesystem::temp_directory_path() / "navrl-rt" / "config.yaml").string();
  save_config(changed, path);
  const Config reloaded = load_config(from_files({path}));
  EXPECT_EQ(reloaded.run.run_id, "rt");
  EXPECT_EQ(reloaded.dds.domain_id, 9);
  EXPECT_EQ(to_yaml(reloaded), to_yaml(changed));
}

TEST_F(ConfigTest, PresetsChangeTheCameraAndCanComeFromAFile) {
  EXPECT_EQ(load_config({}).sim.camera_width, 128);  // fast is the default
  ConfigSources thesis;
  thesis.preset = "thesis";
  const Config t = load_config(thesis);
  EXPECT_EQ(t.run.preset, "thesis");
  EXPECT_EQ(t.sim.camera_width, 480);
  EXPECT_EQ(t.sim.camera_height, 270);
  // A file naming the preset means the same as --preset.
  EXPECT_EQ(load_config(from_files({temp_file("preset.yaml", "run:\n  preset: thesis\n")}))
                .sim.camera_width,
            480);
  // Files still override the preset's values.
  ConfigSources both = from_files({temp_file("cam.yaml", "sim:\n  camera_width: 200\n")});
  both.preset = "thesis";
  EXPECT_EQ(load_config(both).sim.camera_width, 200);
  expect_config_error([] { load_config(sets({"run.preset=huge"})); }, {"'huge'", "fast, thesis"});
}

TEST_F(ConfigTest, FastDdsEnvironmentVariableSelectsProfileFile) {
  const auto xml = temp_file("p.xml", "<profiles/>");
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", xml.c_str(), 1);
  EXPECT_EQ(load_config({}).dds.profile, xml);
  ConfigSources src;
  src.dds_profile = "builtin";  // --dds-profile wins
  EXPECT_EQ(load_config(src).dds.profile, "builtin");
  unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
}

}  // namespace
}  // namespace navrl

namespace navrl {
namespace {

// A resumed run keeps its saved settings where the new command line leaves the default, and
// the command line wins where it sets something else.
TEST(ResumeConfig, SavedSettingsSurviveWhereTheCommandLineLeavesTheDefault) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("navrl-resume" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  ConfigSources started;
  started.overrides = {"ppo.mini_epochs=3", "ppo.entropy_coef=0.002",
                       "learner.validate_episodes=128", "train.max_minutes=33"};
  save_config(load_config(started), (dir / "config.yaml").string());

  ConfigSources resuming;
  resuming.overrides = {"ppo.entropy_coef=0.01", "train.max_minutes=25"};
  std::vector<std::string> restored;
  const Config merged =
      merge_saved_config(load_config(resuming), (dir / "config.yaml").string(), &restored);
  EXPECT_EQ(merged.ppo.mini_epochs, 3);                 // saved, left at the default now
  EXPECT_EQ(merged.learner.validate_episodes, 128);     // saved
  EXPECT_DOUBLE_EQ(merged.ppo.entropy_coef, 0.01);      // the command line wins
  EXPECT_DOUBLE_EQ(merged.train.max_minutes, 25.0);     // the command line wins
  EXPECT_EQ(merged.ppo.horizon, Config{}.ppo.horizon);  // never changed
  EXPECT_EQ(restored.size(), 2u);

  EXPECT_THROW(merge_saved_config(load_config(resuming), (dir / "missing.yaml").string()),
               config::ConfigError);

  // What train --resume and learner --resume call: the run directory's config.yaml, and a
  // line per key taken from it.
  Config in_run = load_config(resuming);
  in_run.run.run_dir = dir.string();
  std::ostringstream log;
  const Config resumed = resume_run_config(in_run, "learner", log);
  EXPECT_EQ(resumed.ppo.mini_epochs, 3);
  EXPECT_NE(log.str().find("learner: --resume keeps 2 setting(s)"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("ppo.mini_epochs: 3"), std::string::npos) << log.str();
  in_run.run.run_dir = (dir / "never-ran").string();  // no saved config: nothing changes
  std::ostringstream quiet;
  EXPECT_EQ(resume_run_config(in_run, "learner", quiet).ppo.mini_epochs,
            load_config(resuming).ppo.mini_epochs);
  EXPECT_TRUE(quiet.str().empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace navrl
