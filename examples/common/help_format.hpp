#pragma once
// The --help of every example: its flags under headings that say what they are for (each flag's
// ->group(...), one of help_groups; the PpoConfig fields last), descriptions wrapped to
// help_columns (CLI11 2.1 does not wrap them). common/test_help.sh checks every example's --help
// for both.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace nasrl_examples {

inline constexpr std::size_t help_columns = 100;
inline constexpr const char* ppo_group = "PPO (PpoConfig)";
// The headings, in the order --help lists them (one not named here comes last).
inline constexpr std::array<const char*, 10> help_groups{
    "Run",        "Quadrotor",  "Walker", "Search", "DARTS", "Sparse policies",
    "Evaluation", "Robustness", "Export", ppo_group};

namespace detail {

// `text` word-wrapped into lines of at most `width` characters (a longer word stays whole).
inline std::vector<std::string> wrap_words(const std::string& text, std::size_t width) {
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string word;
  while (words >> word) {
    if (lines.empty() || lines.back().size() + 1 + word.size() > width)
      lines.push_back(word);
    else
      lines.back() += " " + word;
  }
  return lines;
}

}  // namespace detail

class HelpFormatter : public CLI::Formatter {
 public:
  HelpFormatter() { column_width(36); }  // the flag column: most flags with their default fit it

  std::string make_description(const CLI::App* app) const override {
    std::string text;
    for (const auto& line : detail::wrap_words(CLI::Formatter::make_description(app), help_columns))
      text += line + "\n";
    return text;
  }

  std::string make_option(const CLI::Option* opt, bool is_positional) const override {
    std::string text = "  " + make_option_name(opt, is_positional) + make_option_opts(opt);
    const auto lines = detail::wrap_words(make_option_desc(opt), help_columns - column_width_);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (i == 0 && text.size() < column_width_)
        text.append(column_width_ - text.size(), ' ');
      else
        text += "\n" + std::string(column_width_, ' ');
      text += lines[i];
    }
    return text + "\n";
  }

  // Description, usage, positionals, then the groups in the order of help_groups.
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode) const override {
    std::string text = make_description(app) + make_usage(app, name) + make_positionals(app);
    std::vector<std::string> groups = app->get_groups();
    const auto place = [](const std::string& group) {
      return std::find(help_groups.begin(), help_groups.end(), group) - help_groups.begin();
    };
    std::stable_sort(groups.begin(), groups.end(),
                     [&](const auto& a, const auto& b) { return place(a) < place(b); });
    for (const auto& group : groups) {
      const auto options = app->get_options([&](const CLI::Option* opt) {
        return opt->get_group() == group && opt->nonpositional();
      });
      if (!group.empty() && !options.empty()) text += make_group(group, false, options);
    }
    return text + "\n" + make_footer(app);
  }
};

// The examples' help format; --help heads the Run group.
inline void use_help_format(CLI::App& app) {
  app.formatter(std::make_shared<HelpFormatter>());
  app.get_help_ptr()->group("Run");
}

}  // namespace nasrl_examples
