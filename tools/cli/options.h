#pragma once
// The command line of one program (or one subcommand of it): declared options, parsed into
// values that are read by name, with errors that name the option and say what is wrong.
//
//   ostnav::cli::OptionSet options;
//   options.Required("--out", "DIR", "folder for the report")
//       .Value("--views", "N", "number of views (default 12)")
//       .Flag("--json", "print one JSON object");
//   const ostnav::cli::ParsedOptions parsed = options.Parse(args);  // throws cli::UsageError
//   if (parsed.help()) { std::cout << "usage: ...\n" << options.Help(); return 0; }
//   const long long views = parsed.Integer("--views", 12, 1, 200);
//
// Accepted: `--name value` and `--name=value` (a value may start with '-': `--tip -3,4,5`),
// flags alone, `--help` or `-h` anywhere, and bare words (positionals) where declared. An option
// not declared, a value missing, an option given twice that is not Repeated, a required option
// absent, or a positional too many or too few is a UsageError; the program prints it with its
// usage and exits with the code its usage documents (each program keeps its own codes).
#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::cli {

// A wrong command line; what() names the option (or word) and the reason.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ParsedOptions;

// The options one command declares, and its --help listing of them.
class OptionSet {
 public:
  // --name VALUE, at most once. `value_name` is what --help shows after the name ("DIR").
  OptionSet& Value(const std::string& name, const std::string& value_name, const std::string& help);
  // --name VALUE that must be given.
  OptionSet& Required(const std::string& name, const std::string& value_name,
                      const std::string& help);
  // --name VALUE that may be given many times (ParsedOptions::All).
  OptionSet& Repeated(const std::string& name, const std::string& value_name,
                      const std::string& help);
  // --name [VALUE]: the next word is its value unless it starts with '-' (or --name=VALUE).
  OptionSet& OptionalValue(const std::string& name, const std::string& value_name,
                           const std::string& help);
  // --name alone.
  OptionSet& Flag(const std::string& name, const std::string& help);
  // Bare words: from `min` to `max` of them; `names` is what --help shows ("IN OUT").
  OptionSet& Positionals(const std::string& names, std::size_t min, std::size_t max);

  // Parses `args` (the words after the program, or after its subcommand). Throws UsageError.
  // With --help (or -h) anywhere it only records that help was asked for: nothing is checked.
  ParsedOptions Parse(const std::vector<std::string>& args) const;

  // One line per declared option, in the order declared: "  --out DIR   folder for ...".
  std::string Help() const;
  // A program's --help: `synopsis`, then Help(), then `footer` (the exit codes, say).
  std::string Usage(const std::string& synopsis, const std::string& footer) const;

 private:
  enum class Kind { kValue, kRequired, kRepeated, kOptionalValue, kFlag };
  struct Option {
    std::string name;
    std::string value_name;
    std::string help;
    Kind kind;
  };
  OptionSet& Declare(Option option);
  const Option* Find(const std::string& name) const;

  std::vector<Option> options_;
  std::string positional_names_;
  std::size_t min_positionals_ = 0;
  std::size_t max_positionals_ = 0;

  friend class ParsedOptions;
};

// What a command line said. Reading an option that was not declared is a programming error
// (std::logic_error), so a typo in a name cannot silently read as "not given".
class ParsedOptions {
 public:
  bool help() const { return help_; }

  bool Has(const std::string& name) const;  // given (a value or a flag)
  bool Flag(const std::string& name) const { return Has(name); }
  std::optional<std::string> Get(const std::string& name) const;
  std::string Get(const std::string& name, const std::string& fallback) const;
  std::string Required(const std::string& name) const;  // UsageError "--x is required"
  std::vector<std::string> All(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

  // A finite number: UsageError "--noise-mm: expected a number, got 'abc'".
  std::optional<double> Number(const std::string& name) const;
  double Number(const std::string& name, double fallback) const;
  // A whole number from `low` to `high`:
  // UsageError "--views: expected an integer from 10 to 200, got 'abc'".
  std::optional<long long> Integer(const std::string& name, long long low, long long high) const;
  long long Integer(const std::string& name, long long fallback, long long low,
                    long long high) const;

 private:
  friend class OptionSet;
  ParsedOptions() = default;
  void CheckDeclared(const std::string& name) const;

  std::set<std::string> declared_;  // a copy: the OptionSet may be gone by the time of reading
  bool help_ = false;
  std::map<std::string, std::vector<std::string>> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positionals_;
};

// The words of a command line from argv[first] on (argv[0] is the program).
std::vector<std::string> Arguments(int argc, char** argv, int first = 1);

// The same parsing for values that are not a whole option (list items, parts of "A:B"):
// `what` names the option in the error.
double ParseNumber(const std::string& what, const std::string& text);
long long ParseInteger(const std::string& what, const std::string& text, long long low,
                       long long high);
// "1,2,3" -> {1, 2, 3}; with `count` > 0 exactly that many
// (UsageError "--tip: expected 3 comma-separated numbers, got '1,2'").
std::vector<double> ParseNumbers(const std::string& what, const std::string& text,
                                 std::size_t count = 0);
// Cutting text at a separator: core/split.h (ostnav::Split).

}  // namespace ostnav::cli
