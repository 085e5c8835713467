// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/history.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

extern char** environ;

namespace lander::trainer {

namespace {

// The title goes between single quotes in the script, which has no escape for them.
Status WriteGnuplotScript(const std::string& script_path, const std::string& title,
                          double solved_threshold) {
  std::string safe_title = title;
  std::replace(safe_title.begin(), safe_title.end(), '\'', ' ');
  std::ofstream gp(script_path);
  if (!gp) return Status::Internal("cannot write " + script_path);
  // Paths are relative: gnuplot runs with the output folder as its working directory.
  gp << "set terminal pngcairo size 1200,900 font 'sans,10'\n"
        "set output 'training.png'\n"
        "set datafile separator ','\n"
        "set multiplot layout 2,1 title '"
     << safe_title
     << "'\n"
        "set title 'Reward'\n"
        "set xlabel 'episode'\n"
        "set ylabel 'return'\n"
        "set grid\n"
        "set key bottom right\n"
        "plot 'episodes.csv' skip 1 using 1:3 with lines lc rgb '#9ecae1' title 'episode', \\\n"
        "     '' skip 1 using 1:5 with lines lw 2 lc rgb '#08519c' title 'mean of last 100', \\\n"
        "     "
     << solved_threshold
     << " with lines dt 2 lc rgb '#31a354' title 'solved'\n"
        "set title 'Losses'\n"
        "set xlabel 'update'\n"
        "set ylabel 'policy loss'\n"
        "set y2label 'value loss'\n"
        "set ytics nomirror\n"
        "set y2tics\n"
        "set key top right\n"
        "plot 'updates.csv' skip 1 using 1:4 with lines lc rgb '#e6550d' title 'policy loss' "
        "axes x1y1, \\\n"
        "     '' skip 1 using 1:5 with lines lc rgb '#756bb1' title 'value loss' axes x1y2\n"
        "unset multiplot\n";
  if (!gp) return Status::Internal("cannot write " + script_path);
  return Status::Ok();
}

// `script_path` only names the script in errors: gnuplot reads training.gp from `base`.
Status RunGnuplot(const std::filesystem::path& base, const std::string& script_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // Keep gnuplot's chatter out of the trainer's stdout.
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  const std::string cwd = base.string();
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  char arg0[] = "gnuplot";
  char arg1[] = "training.gp";
  char* argv[] = {arg0, arg1, nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    return Status::Unavailable(std::string("cannot run gnuplot (install gnuplot-nox): ") +
                               std::strerror(rc));
  }
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    return Status::Internal("gnuplot failed on " + script_path);
  }
  return Status::Ok();
}

}  // namespace

void History::AddEpisode(int64_t env_steps, const FinishedEpisode& episode) {
  EpisodeRow row;
  row.episode = static_cast<int64_t>(episodes_.size()) + 1;
  row.env_steps = env_steps;
  row.episode_return = episode.episode_return;
  row.length = episode.length;
  episodes_.push_back(row);
  episodes_.back().mean100 = MeanOfLast(100);
}

void History::AddUpdate(int64_t env_steps, const UpdateStats& stats) {
  updates_.push_back({.update = static_cast<int64_t>(updates_.size()) + 1,
                      .env_steps = env_steps,
                      .episodes = static_cast<int64_t>(episodes_.size()),
                      .stats = stats});
}

double History::MeanOfLast(int n) const {
  const size_t count = std::min(episodes_.size(), static_cast<size_t>(n));
  if (count == 0) return 0;
  double sum = 0;
  for (size_t i = episodes_.size() - count; i < episodes_.size(); ++i) {
    sum += episodes_[i].episode_return;
  }
  return sum / static_cast<double>(count);
}

nlohmann::json History::ToJson() const {
  nlohmann::json e = {{"env_steps", nlohmann::json::array()},
                      {"return", nlohmann::json::array()},
                      {"length", nlohmann::json::array()}};
  for (const EpisodeRow& r : episodes_) {
    e["env_steps"].push_back(r.env_steps);
    e["return"].push_back(r.episode_return);
    e["length"].push_back(r.length);
  }
  nlohmann::json u = nlohmann::json::array();
  for (const UpdateRow& r : updates_) {
    const UpdateStats& s = r.stats;
    u.push_back({r.env_steps, r.episodes, s.policy_loss, s.value_loss, s.entropy, s.approx_kl,
                 s.clip_fraction, s.explained_variance, s.learning_rate, s.grad_norm});
  }
  nlohmann::json v = nlohmann::json::array();
  for (const ValidationRow& r : validations_) {
    v.push_back({r.env_steps, r.updates, r.mean, r.stddev, r.min, r.sampled_episodes,
                 r.sampled_mean, r.sampled_min, r.sampled_landed});
  }
  return {{"episodes", e}, {"updates", u}, {"validations", v}};
}

const ValidationRow* History::BestValidation() const {
  const std::vector<const ValidationRow*> best = BestValidations(1);
  return best.empty() ? nullptr : best.front();
}

std::vector<const ValidationRow*> History::BestValidations(int k) const {
  std::vector<const ValidationRow*> rows;
  for (const ValidationRow& row : validations_) rows.push_back(&row);
  std::stable_sort(rows.begin(), rows.end(), [](const ValidationRow* a, const ValidationRow* b) {
    return a->score() > b->score();
  });
  if (rows.size() > static_cast<size_t>(std::max(k, 0))) rows.resize(std::max(k, 0));
  return rows;
}

Status History::FromJson(const nlohmann::json& j) {
  History h;
  try {
    const auto& e = j.at("episodes");
    const auto& steps = e.at("env_steps");
    const auto& returns = e.at("return");
    const auto& lengths = e.at("length");
    if (steps.size() != returns.size() || steps.size() != lengths.size()) {
      return Status::DataLoss("checkpoint history has columns of different lengths");
    }
    for (size_t i = 0; i < steps.size(); ++i) {
      h.AddEpisode(steps[i].get<int64_t>(),
                   {.episode_return = returns[i].get<double>(), .length = lengths[i].get<int>()});
    }
    for (const auto& u : j.at("updates")) {
      const UpdateStats s{.policy_loss = u.at(2).get<double>(),
                          .value_loss = u.at(3).get<double>(),
                          .entropy = u.at(4).get<double>(),
                          .approx_kl = u.at(5).get<double>(),
                          .clip_fraction = u.at(6).get<double>(),
                          .explained_variance = u.at(7).get<double>(),
                          .learning_rate = u.at(8).get<double>(),
                          .grad_norm = u.at(9).get<double>()};
      h.updates_.push_back({.update = static_cast<int64_t>(h.updates_.size()) + 1,
                            .env_steps = u.at(0).get<int64_t>(),
                            .episodes = u.at(1).get<int64_t>(),
                            .stats = s});
    }
    // Checkpoints written before validations existed have none; before sampled validation,
    // rows of 5 values.
    for (const auto& v : j.value("validations", nlohmann::json::array())) {
      ValidationRow row{.env_steps = v.at(0).get<int64_t>(),
                        .updates = v.at(1).get<int64_t>(),
                        .mean = v.at(2).get<double>(),
                        .stddev = v.at(3).get<double>(),
                        .min = v.at(4).get<double>()};
      if (v.size() >= 9) {
        row.sampled_episodes = v.at(5).get<int>();
        row.sampled_mean = v.at(6).get<double>();
        row.sampled_min = v.at(7).get<double>();
        row.sampled_landed = v.at(8).get<int>();
      }
      h.validations_.push_back(row);
    }
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss(std::string("checkpoint history is malformed: ") + e.what());
  }
  *this = std::move(h);
  return Status::Ok();
}

Status History::WriteCsv(const std::string& dir) const {
  const std::filesystem::path base(dir);
  {
    std::ofstream out(base / "episodes.csv");
    if (!out) return Status::Internal("cannot write " + (base / "episodes.csv").string());
    out << "episode,env_steps,return,length,mean100\n";
    for (const EpisodeRow& r : episodes_) {
      out << r.episode << ',' << r.env_steps << ',' << r.episode_return << ',' << r.length << ','
          << r.mean100 << '\n';
    }
    if (!out) return Status::Internal("cannot write " + (base / "episodes.csv").string());
  }
  if (!validations_.empty()) {
    std::ofstream out(base / "validations.csv");
    if (!out) return Status::Internal("cannot write " + (base / "validations.csv").string());
    out << "env_steps,updates,mean,stddev,min,sampled_episodes,sampled_mean,sampled_min,"
           "sampled_landed,score\n";
    for (const ValidationRow& r : validations_) {
      out << r.env_steps << ',' << r.updates << ',' << r.mean << ',' << r.stddev << ',' << r.min
          << ',' << r.sampled_episodes << ',' << r.sampled_mean << ',' << r.sampled_min << ','
          << r.sampled_landed << ',' << r.score() << '\n';
    }
    if (!out) return Status::Internal("cannot write " + (base / "validations.csv").string());
  }
  std::ofstream out(base / "updates.csv");
  if (!out) return Status::Internal("cannot write " + (base / "updates.csv").string());
  out << "update,env_steps,episodes,policy_loss,value_loss,entropy,approx_kl,clip_fraction,"
         "explained_variance,learning_rate,grad_norm\n";
  for (const UpdateRow& r : updates_) {
    const UpdateStats& s = r.stats;
    out << r.update << ',' << r.env_steps << ',' << r.episodes << ',' << s.policy_loss << ','
        << s.value_loss << ',' << s.entropy << ',' << s.approx_kl << ',' << s.clip_fraction << ','
        << s.explained_variance << ',' << s.learning_rate << ',' << s.grad_norm << '\n';
  }
  if (!out) return Status::Internal("cannot write " + (base / "updates.csv").string());
  return Status::Ok();
}

Status PlotHistory(const std::string& dir, const std::string& title, double solved_threshold) {
  const std::filesystem::path base(dir);
  const std::string script_path = (base / "training.gp").string();
  LANDER_RETURN_IF_ERROR(WriteGnuplotScript(script_path, title, solved_threshold));
  return RunGnuplot(base, script_path);
}

}  // namespace lander::trainer
