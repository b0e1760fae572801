#include "tools/cli/options.h"

#include "core/split.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <string>

namespace ostnav::cli {
namespace {

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

// "-x" is an option that does not exist; "-3,4,5" and "-.5" are values or positionals.
bool LooksLikeShortOption(const std::string& word) {
  return word.size() > 1 && word[0] == '-' &&
         !(std::isdigit(static_cast<unsigned char>(word[1])) || word[1] == '.');
}

}  // namespace

// ----------------------------------------------------------------------------------------------
// Declaring

OptionSet& OptionSet::Declare(Option option) {
  if (!StartsWith(option.name, "--") || Find(option.name) != nullptr ||
      option.name.find('=') != std::string::npos) {
    throw std::logic_error("cli::OptionSet: bad or repeated option name '" + option.name + "'");
  }
  try {
    CLI::App().add_option(option.name);  // a name CLI11 would refuse, refused at declaration
  } catch (const CLI::ConstructionError& e) {
    throw std::logic_error("cli::OptionSet: option name '" + option.name + "': " + e.what());
  }
  options_.push_back(std::move(option));
  return *this;
}

OptionSet& OptionSet::Value(const std::string& name, const std::string& value_name,
                            const std::string& help) {
  return Declare({name, value_name, help, Kind::kValue});
}

OptionSet& OptionSet::Required(const std::string& name, const std::string& value_name,
                               const std::string& help) {
  return Declare({name, value_name, help, Kind::kRequired});
}

OptionSet& OptionSet::Repeated(const std::string& name, const std::string& value_name,
                               const std::string& help) {
  return Declare({name, value_name, help, Kind::kRepeated});
}

OptionSet& OptionSet::OptionalValue(const std::string& name, const std::string& value_name,
                                    const std::string& help) {
  return Declare({name, value_name, help, Kind::kOptionalValue});
}

OptionSet& OptionSet::Flag(const std::string& name, const std::string& help) {
  return Declare({name, "", help, Kind::kFlag});
}

OptionSet& OptionSet::Positionals(const std::string& names, std::size_t min, std::size_t max) {
  positional_names_ = names;
  min_positionals_ = min;
  max_positionals_ = std::max(min, max);
  return *this;
}

const OptionSet::Option* OptionSet::Find(const std::string& name) const {
  for (const Option& option : options_) {
    if (option.name == name) return &option;
  }
  return nullptr;
}

// ----------------------------------------------------------------------------------------------
// Parsing: CLI11 splits the words into options, values and positionals; the checks after it give
// our wording, in the order a reader fixes them (a misspelt name before "--out is required").

namespace {

constexpr const char* kPositionals = "positionals";  // no dashes: CLI11's positional option

// "--out needs a value (--out DIR)".
std::string NeedsAValue(const std::string& name, const std::string& value_name) {
  return name + " needs a value (" + name + " " + value_name + ")";
}

// The part of "--name=value" before '='.
std::string NameOf(const std::string& word) {
  return word.substr(0, word.find('='));
}

}  // namespace

ParsedOptions OptionSet::Parse(const std::vector<std::string>& args) const {
  ParsedOptions parsed;
  for (const Option& option : options_) parsed.declared_.insert(option.name);
  // Before CLI11: it would stop at the first wrong word and never see a later --help.
  if (std::any_of(args.begin(), args.end(),
                  [](const std::string& a) { return a == "--help" || a == "-h"; })) {
    parsed.help_ = true;
    return parsed;
  }

  CLI::App app;
  app.set_help_flag();  // --help only recorded (above): CLI11's would print and exit
  app.allow_extras();   // unknown words are reported below, in our wording and order
  std::vector<CLI::Option*> cli_options;  // parallel to options_
  for (const Option& option : options_) {
    CLI::Option* added =
        option.kind == Kind::kFlag ? app.add_flag(option.name) : app.add_option(option.name);
    // --x [VALUE]: CLI11 takes the next word only if it does not look like an option.
    if (option.kind == Kind::kOptionalValue) added->expected(0, 1);
    // Every word given is kept, so "given twice" is ours to say (below).
    cli_options.push_back(added->multi_option_policy(CLI::MultiOptionPolicy::TakeAll));
  }
  CLI::Option* positionals = nullptr;
  if (max_positionals_ > 0) {
    // Eats up to max; more go to the extras. Fewer is checked below against min.
    positionals = app.add_option(kPositionals)
                      ->expected(static_cast<int>(max_positionals_))
                      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  }

  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses from the back
  try {
    app.parse(reversed);
  } catch (const CLI::ArgumentMismatch& e) {
    // Thrown only when the words ran out before an option's value: the last word is the option.
    const Option* option = args.empty() ? nullptr : Find(NameOf(args.back()));
    if (option == nullptr) throw UsageError(e.what());
    throw UsageError(NeedsAValue(option->name, option->value_name));
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }

  const std::vector<std::string> extras = app.remaining();
  if (!extras.empty()) {
    const std::string& word = extras.front();
    if (StartsWith(word, "--") || LooksLikeShortOption(word)) {
      throw UsageError("unknown option '" + NameOf(word) + "'");
    }
    std::string message = "unexpected argument '" + word + "'";
    if (max_positionals_ > 0) {
      message += " (expected ";
      message += positional_names_;
      message += ")";
    }
    throw UsageError(message);
  }

  for (std::size_t o = 0; o < options_.size(); ++o) {
    const Option& option = options_[o];
    const std::vector<std::string>& results = cli_options[o]->results();
    if (results.empty()) continue;
    if (option.kind == Kind::kFlag) {
      // CLI11 records a bare flag as "true" and --flag=VALUE as VALUE.
      for (const std::string& result : results) {
        if (result != "true") throw UsageError(option.name + " takes no value");
      }
    } else {
      // CLI11 takes the next word as a value whatever it is; a following option is a forgotten
      // value, not the value: "--out --json".
      for (const std::string& result : results) {
        if (option.kind != Kind::kOptionalValue && StartsWith(result, "--")) {
          throw UsageError(NeedsAValue(option.name, option.value_name));
        }
      }
    }
    if (results.size() > 1 && option.kind != Kind::kRepeated) {
      throw UsageError(option.name + " is given twice");
    }
    if (option.kind == Kind::kFlag) {
      parsed.flags_.insert(option.name);
    } else {
      parsed.values_[option.name] = results;
    }
  }

  for (const Option& option : options_) {
    if (option.kind == Kind::kRequired && parsed.values_.count(option.name) == 0) {
      throw UsageError(option.name + " " + option.value_name + " is required");
    }
  }
  if (positionals != nullptr) parsed.positionals_ = positionals->results();
  if (parsed.positionals_.size() < min_positionals_) {
    throw UsageError("expected " + positional_names_ + ", got " +
                     std::to_string(parsed.positionals_.size()) + " argument(s)");
  }
  return parsed;
}

std::string OptionSet::Help() const {
  std::vector<std::string> heads;
  std::size_t width = 0;
  for (const Option& option : options_) {
    std::string head = "  ";
    head += option.name;
    if (option.kind == Kind::kOptionalValue) {
      head += " [" + option.value_name + "]";
    } else if (!option.value_name.empty()) {
      head += " " + option.value_name;
    }
    width = std::max(width, head.size());
    heads.push_back(head);
  }
  width = std::min<std::size_t>(width, 30);
  std::string text;
  for (std::size_t o = 0; o < options_.size(); ++o) {
    text += heads[o];
    // A head longer than the column puts its help on the next line.
    const std::string indent(width + 2, ' ');
    text += heads[o].size() > width ? "\n" + indent : std::string(width + 2 - heads[o].size(), ' ');
    for (char c : options_[o].help) {
      text += c;
      if (c == '\n') text += indent;
    }
    if (options_[o].kind == Kind::kRequired) text += " (required)";
    if (options_[o].kind == Kind::kRepeated) text += " (repeatable)";
    text += "\n";
  }
  return text;
}

std::string OptionSet::Usage(const std::string& synopsis, const std::string& footer) const {
  std::string text = synopsis;
  text += Help();
  text += footer;
  return text;
}

std::vector<std::string> Arguments(int argc, char** argv, int first) {
  if (argc <= first) return {};
  return std::vector<std::string>(argv + first, argv + argc);
}

// ----------------------------------------------------------------------------------------------
// Reading

void ParsedOptions::CheckDeclared(const std::string& name) const {
  if (declared_.count(name) == 0) {
    throw std::logic_error("cli::ParsedOptions: '" + name + "' was not declared");
  }
}

bool ParsedOptions::Has(const std::string& name) const {
  CheckDeclared(name);
  return flags_.count(name) != 0 || values_.count(name) != 0;
}

std::optional<std::string> ParsedOptions::Get(const std::string& name) const {
  CheckDeclared(name);
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second.front();
}

std::string ParsedOptions::Get(const std::string& name, const std::string& fallback) const {
  return Get(name).value_or(fallback);
}

std::string ParsedOptions::Required(const std::string& name) const {
  const std::optional<std::string> value = Get(name);
  if (!value) throw UsageError(name + " is required");
  return *value;
}

std::vector<std::string> ParsedOptions::All(const std::string& name) const {
  CheckDeclared(name);
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::optional<double> ParsedOptions::Number(const std::string& name) const {
  const std::optional<std::string> text = Get(name);
  if (!text) return std::nullopt;
  return ParseNumber(name, *text);
}

double ParsedOptions::Number(const std::string& name, double fallback) const {
  return Number(name).value_or(fallback);
}

std::optional<long long> ParsedOptions::Integer(const std::string& name, long long low,
                                                long long high) const {
  const std::optional<std::string> text = Get(name);
  if (!text) return std::nullopt;
  return ParseInteger(name, *text, low, high);
}

long long ParsedOptions::Integer(const std::string& name, long long fallback, long long low,
                                 long long high) const {
  return Integer(name, low, high).value_or(fallback);
}

// ----------------------------------------------------------------------------------------------
// Values

double ParseNumber(const std::string& what, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(value)) {
    throw UsageError(what + ": expected a number, got '" + text + "'");
  }
  return value;
}

long long ParseInteger(const std::string& what, const std::string& text, long long low,
                       long long high) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || value < low || value > high) {
    throw UsageError(what + ": expected an integer from " + std::to_string(low) + " to " +
                     std::to_string(high) + ", got '" + text + "'");
  }
  return value;
}

std::vector<double> ParseNumbers(const std::string& what, const std::string& text,
                                 std::size_t count) {
  const std::vector<std::string> parts = ostnav::Split(text, ',');
  if (count > 0 && parts.size() != count) {
    throw UsageError(what + ": expected " + std::to_string(count) +
                     " comma-separated numbers, got '" + text + "'");
  }
  std::vector<double> values;
  for (const std::string& part : parts) values.push_back(ParseNumber(what, part));
  return values;
}

}  // namespace ostnav::cli
