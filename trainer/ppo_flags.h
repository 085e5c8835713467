// Copyright 2026 The Lunar Lander Service Authors.
//
// The fast preset's hyperparameter flags (`--lr`, `--epochs`, `--init-log-std`, ...) on a
// CLI11 command. Their defaults depend on the variant (FastPpoDefaults(continuous)), which is
// known only once the whole command line is parsed; so the flags parse into a scratch config
// and Resolve starts from the variant's defaults and takes exactly the fields whose flag was
// given. Every flag therefore overrides either variant's default.
//
// Thread-safety: none; used by main() while parsing.

#ifndef LANDER_TRAINER_PPO_FLAGS_H_
#define LANDER_TRAINER_PPO_FLAGS_H_

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "server/sim/status.h"
#include "trainer/ppo.h"

namespace lander::trainer {

// Hidden layer widths as --hidden takes them: "64,64".
std::string WidthList(const std::vector<int>& widths);

class FastPpoFlags {
 public:
  // Adds the flags to `app`; the help of each shows both variants' defaults where they differ.
  // `app` must outlive this object's use in Resolve.
  void Add(CLI::App* app);

  // The config for the variant: its defaults, overridden by every flag given.
  // REQUIRES: `app` was parsed. INVALID_ARGUMENT for a --hidden that is not a width list.
  Status Resolve(bool continuous, PpoConfig* out) const;

 private:
  // Adds option (or on/off flag, for bool fields) `names` writing parsed_.*field.
  template <typename T>
  CLI::Option* Bind(CLI::App* app, const std::string& names, T PpoConfig::*field,
                    const std::string& help);

  struct Field {
    const CLI::Option* option;
    std::function<void(const PpoConfig& from, PpoConfig* to)> copy;
  };
  PpoConfig parsed_;
  std::string hidden_;
  const CLI::Option* hidden_option_ = nullptr;
  std::vector<Field> fields_;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_PPO_FLAGS_H_
