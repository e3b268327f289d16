#pragma once
// The configuration of a resumed run (`navrl train --resume`): the run keeps what it was
// started with. Every key that the new command line leaves at its preset default takes the
// value saved in the run's config.yaml; keys the command line sets to something else
// (--set, --config, --max-minutes, ...) win. Sample Factory resumes the same way from its
// saved cfg.json. A key set back to its default on the resuming command line cannot be told
// from one left alone: edit the saved config.yaml for that.

#include <iosfwd>
#include <string>
#include <vector>

#include "config/config.h"

namespace navrl {

// `current`: the resolved configuration of the resuming command line; `saved_path`: the
// run's config.yaml. Returns the merged, validated configuration; `restored` (if given)
// receives "key: value" for every key taken from the saved file. Throws ConfigError if the
// saved file cannot be read or holds a key or value that is not allowed.
Config merge_saved_config(const Config& current, const std::string& saved_path,
                          std::vector<std::string>* restored = nullptr);

// What `navrl train --resume` and `navrl learner --resume` both do: when the run directory
// (`current.run.run_dir`) holds a config.yaml, merge it as above and print the keys taken
// from it to `log`, prefixed by `who`. Without a saved config.yaml, `current` is returned.
Config resume_run_config(const Config& current, const std::string& who, std::ostream& log);

}  // namespace navrl
