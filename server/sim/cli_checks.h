// Copyright 2026 The Lunar Lander Service Authors.
//
// CLI11 validators shared by every binary of the project (lander-server, lander-client,
// lander-train, lander-sim, lander-gif-frame), so that an impossible flag value is refused
// the same way everywhere: before anything starts, with a message that names the flag, the
// value and what would be accepted. Header-only; include it only from code that links
// CLI11::CLI11.
//
// Thread-safety: validators are used while parsing the command line, on one thread.

#ifndef LANDER_SIM_CLI_CHECKS_H_
#define LANDER_SIM_CLI_CHECKS_H_

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "server/sim/host_port.h"
#include "server/sim/quoted.h"

namespace lander::cli {

// An address to listen on: HOST:PORT (port 0: any free port) or unix:PATH. `allow_empty`
// admits "" (e.g. --metrics "" disables the endpoint).
inline CLI::Validator ListenAddress(bool allow_empty = false) {
  return CLI::Validator(
      [allow_empty](std::string& value) -> std::string {
        if (value.empty()) return allow_empty ? "" : "the address is empty";
        if (value.starts_with("unix:")) return value.size() > 5 ? "" : "unix: needs a path";
        return CheckHostPort(value, 0);
      },
      "HOST:PORT", "listen address");
}

// A gRPC target to connect to: HOST:PORT (port 1..65535), dns:///HOST:PORT, ipv4:/ipv6:
// address lists, or unix:PATH.
inline CLI::Validator GrpcTarget() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (value.starts_with("unix:") || value.starts_with("unix-abstract:")) {
          return value.find(':') + 1 < value.size() ? "" : "a unix target needs a path";
        }
        std::string_view rest = value;
        for (std::string_view scheme : {"dns:///", "dns:", "ipv4:", "ipv6:"}) {
          if (rest.starts_with(scheme)) {
            rest.remove_prefix(scheme.size());
            break;
          }
        }
        // Address lists (ipv4:a:1,b:2) are checked element by element.
        while (true) {
          const size_t comma = rest.find(',');
          const std::string why = CheckHostPort(rest.substr(0, comma), 1);
          if (!why.empty()) return why;
          if (comma == std::string_view::npos) return "";
          rest.remove_prefix(comma + 1);
        }
      },
      "TARGET", "gRPC target");
}

// A number in [low, high]: refuses text that is not a number of type T, NaN and infinities,
// and values outside, with the bounds written as people write them ("0..1024", not CLI11's
// 300-digit rendering of a double's maximum).
template <typename T>
CLI::Validator Between(T low, T high) {
  auto text = [](T v) {
    char buffer[32];
    if constexpr (std::is_floating_point_v<T>) {
      std::snprintf(buffer, sizeof(buffer), "%g", static_cast<double>(v));
    } else {
      std::snprintf(buffer, sizeof(buffer), "%lld", static_cast<long long>(v));
    }
    return std::string(buffer);
  };
  const std::string range = text(low) + ".." + text(high);
  return CLI::Validator(
      [low, high, range](std::string& value) -> std::string {
        T x{};
        if (!CLI::detail::lexical_cast(value, x)) {
          return Quoted(value) + " is not " +
                 (std::is_floating_point_v<T> ? "a number" : "a whole number") + " in " + range;
        }
        if constexpr (std::is_floating_point_v<T>) {
          if (!std::isfinite(x)) return Quoted(value) + " is not a finite number in " + range;
        }
        if (x < low || x > high) return value + " is outside " + range;
        return "";
      },
      "in " + range, "range " + range);
}

// A whole number >= 0 for an unsigned option (seeds): CLI11 itself reads "-1" as 2^64 - 1.
inline CLI::Validator Unsigned() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        uint64_t x = 0;
        if (value.starts_with('-') || !CLI::detail::lexical_cast(value, x)) {
          return Quoted(value) + " is not a whole number in 0..18446744073709551615";
        }
        return "";
      },
      "UINT", "unsigned");
}

// A value gRPC can carry as metadata (e.g. a client id): 1..128 printable ASCII characters.
inline CLI::Validator MetadataValue() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (value.empty() || value.size() > 128) return "must be 1..128 characters long";
        for (unsigned char c : value) {
          if (c < 0x20 || c > 0x7e) return "may hold only printable ASCII characters";
        }
        return "";
      },
      "TEXT", "metadata value");
}

// A file that can be created or overwritten: its directory exists and it is not a directory.
inline CLI::Validator OutputFile() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        namespace fs = std::filesystem;
        if (value.empty()) return "the path is empty";
        const fs::path path(value);
        std::error_code ec;
        if (fs::is_directory(path, ec)) return Quoted(value) + " is a directory, not a file";
        const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
        if (!fs::is_directory(dir, ec)) {
          return "the directory of " + Quoted(value) + " (" + dir.string() + ") does not exist";
        }
        return "";
      },
      "FILE", "output file");
}

// A directory to write into (created if missing): anything but an existing non-directory.
inline CLI::Validator OutputDirectory() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::error_code ec;
        if (value.empty()) return "the path is empty";
        if (std::filesystem::exists(value, ec) && !std::filesystem::is_directory(value, ec)) {
          return Quoted(value) + " exists and is not a directory";
        }
        return "";
      },
      "DIR", "output directory");
}

// A comma-separated list of 1..max_items elements, each passing `element`.
inline CLI::Validator ListOf(CLI::Validator element, size_t max_items) {
  return CLI::Validator(
      [element, max_items](std::string& value) -> std::string {
        std::vector<std::string> items = CLI::detail::split(value, ',');
        if (value.empty() || items.size() > max_items) {
          return "give 1.." + std::to_string(max_items) + " comma-separated values";
        }
        for (std::string& item : items) {
          const std::string why = element(item);
          if (!why.empty()) return "element " + Quoted(item) + ": " + why;
        }
        return "";
      },
      "LIST", "list");
}

// Parses the command line. Returns nullopt to go on, or the code to exit with at once: 0
// after --help or --version, 2 for a command line that is refused (CLI11 has printed its
// message). One code for every refusal, as POSIX tools and argparse use it, in place of
// CLI11's code per kind of error (106, 109, ...), so scripts can tell "bad flags" from a
// failed run.
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace lander::cli

#endif  // LANDER_SIM_CLI_CHECKS_H_
