// The seed's Table I on canned callbacks: which rows there are, in which order, with which step
// counts, judged by the task's judge, and the JSON record.

#include <catch2/catch.hpp>
#include <nasrl/pipeline/record_json.hpp>
#include <nasrl/pipeline/table_one.hpp>
#include <string>
#include <vector>

using namespace nasrl;

namespace {

// A candidate says how it was made; the judge turns that into its row's mean return.
struct Made {
  std::string how;
  long steps = 0;
};

struct Calls {
  std::vector<std::string> log;  // every callback, in order, with its steps

  pipeline::TableOneTask<Made> task() {
    pipeline::TableOneTask<Made> t;
    t.estimate = [this](const arch::Architecture& arch) {
      log.push_back("estimate " + arch.to_string());
      return Made{"estimate", 0};
    };
    t.judge = [this](const Made& made) {
      log.push_back("judge " + made.how);
      eval::ArchitectureResult row;
      row.arch = made.how;
      row.mean_return = static_cast<double>(made.steps);
      row.episodes = 100;
      row.metrics = {{"fall", 0.0}};
      return row;
    };
    t.finetune = [this, judge = t.judge](const arch::Architecture&, long steps) {
      log.push_back("finetune " + std::to_string(steps));
      const Made made{"finetuned", steps};
      return pipeline::Trained<Made>{made, judge(made), 2.0};
    };
    t.from_scratch = [this, judge = t.judge](const arch::Architecture&, long steps) {
      log.push_back("scratch " + std::to_string(steps));
      const Made made{"scratch", steps};
      return pipeline::Trained<Made>{made, judge(made), 3.0};
    };
    return t;
  }
};

std::vector<std::string> names(const pipeline::TableOne& table) {
  std::vector<std::string> out;
  for (const auto& row : table.rows) out.push_back(row.name);
  return out;
}

const auto arch_16_8 = arch::Architecture::parse("16-8");

}  // namespace

TEST_CASE(
    "Table I has the estimate, the fine-tuned estimate and PPO from scratch at f and at "
    "search + f steps",
    "[pipeline][table_one]") {
  Calls calls;
  const auto table = pipeline::table_one(arch_16_8, {1000, 9.0, 50, false}, calls.task());
  REQUIRE(names(table) == std::vector<std::string>{"ghn_estimate", "ghn_finetuned",
                                                   "ppo_scratch_finetune_steps",
                                                   "ppo_scratch_all_steps"});
  REQUIRE(table.arch == "16-8");
  REQUIRE(table.search_steps == 1000);
  REQUIRE(table.finetune_steps == 50);
  REQUIRE(table.rows[0].row.arch == "estimate");
  REQUIRE(table.rows[0].train_seconds == 9.0);  // the search's time stands for the estimate's
  REQUIRE(table.rows[1].row.mean_return == 50);
  REQUIRE(table.rows[1].train_seconds == 2.0);
  REQUIRE(table.rows[2].row.mean_return == 50);
  REQUIRE(table.rows[3].row.mean_return == 1050);
  REQUIRE(table.rows[3].train_seconds == 3.0);
  REQUIRE(calls.log == std::vector<std::string>{"estimate 16-8", "judge estimate", "finetune 50",
                                                "judge finetuned", "scratch 50", "judge scratch",
                                                "scratch 1050", "judge scratch"});
}

TEST_CASE(
    "Table I without fine-tuning steps is the estimate against PPO from scratch at the "
    "search's steps",
    "[pipeline][table_one]") {
  Calls calls;
  auto task = calls.task();
  task.finetune = nullptr;  // not needed without fine-tuning
  const auto table = pipeline::table_one(arch_16_8, {1000, 9.0, 0, false}, task);
  REQUIRE(names(table) == std::vector<std::string>{"ghn_estimate", "ppo_scratch_all_steps"});
  REQUIRE(table.rows[1].row.mean_return == 1000);
  REQUIRE(pipeline::table_one(arch_16_8, {1000, 9.0, 1, false}, calls.task()).rows.size() == 4);
}

TEST_CASE("Table I gives the estimate its equal-steps peer when the plan asks",
          "[pipeline][table_one]") {
  Calls calls;
  const auto table = pipeline::table_one(arch_16_8, {1000, 9.0, 50, true}, calls.task());
  REQUIRE(names(table) == std::vector<std::string>{"ghn_estimate", "ppo_scratch_search_steps",
                                                   "ghn_finetuned", "ppo_scratch_finetune_steps",
                                                   "ppo_scratch_all_steps"});
  REQUIRE(table.rows[1].row.mean_return == 1000);
  REQUIRE(pipeline::table_one(arch_16_8, {1000, 9.0, 0, true}, calls.task()).rows.size() == 2);
}

TEST_CASE("Table I reuses an architecture the caller has already fine-tuned",
          "[pipeline][table_one]") {
  Calls calls;
  eval::ArchitectureResult kept;
  kept.arch = "kept";
  kept.mean_return = -7;
  const auto table = pipeline::table_one(arch_16_8, {1000, 9.0, 50, false}, calls.task(),
                                         pipeline::Trained<Made>{Made{"finetuned", 50}, kept, 4.0});
  REQUIRE(table.rows[1].name == "ghn_finetuned");
  REQUIRE(table.rows[1].row.arch == "kept");
  REQUIRE(table.rows[1].row.mean_return == -7);
  REQUIRE(table.rows[1].train_seconds == 4.0);
  for (const auto& call : calls.log) REQUIRE(call.rfind("finetune", 0) != 0);
}

TEST_CASE("Table I refuses missing callbacks and bad step counts, naming them",
          "[pipeline][table_one]") {
  Calls calls;
  auto task = calls.task();
  REQUIRE_THROWS_WITH(pipeline::table_one(arch_16_8, {0, 1.0, 0, false}, task),
                      Catch::Contains("search_steps = 0"));
  REQUIRE_THROWS_WITH(pipeline::table_one(arch_16_8, {10, 1.0, -1, false}, task),
                      Catch::Contains("finetune_steps = -1"));
  task.finetune = nullptr;
  REQUIRE_THROWS_WITH(pipeline::table_one(arch_16_8, {10, 1.0, 5, false}, task),
                      Catch::Contains("finetune when finetune_steps > 0"));
  REQUIRE_THROWS_WITH(pipeline::table_one(arch_16_8, {10, 1.0, 0, false}, calls.task(),
                                          pipeline::Trained<Made>{Made{"finetuned", 5}, {}, 1.0}),
                      Catch::Contains("finetune_steps = 0"));
  REQUIRE(calls.log.empty());
}

TEST_CASE("add_table_one records every row with its training time and the step counts",
          "[pipeline][table_one]") {
  Calls calls;
  const auto table = pipeline::table_one(arch_16_8, {1000, 9.0, 50, false}, calls.task());
  nlohmann::json record;
  pipeline::add_table_one(record, table);
  const auto& json = record.at("table_1");
  REQUIRE(json.at("search_steps") == 1000);
  REQUIRE(json.at("finetune_steps") == 50);
  REQUIRE(json.at("ghn_estimate").at("train_seconds") == 9.0);
  REQUIRE(json.at("ghn_finetuned").at("mean_return") == 50);
  REQUIRE(json.at("ppo_scratch_finetune_steps").at("train_seconds") == 3.0);
  REQUIRE(json.at("ppo_scratch_all_steps").at("mean_return") == 1050);
  REQUIRE(json.at("ppo_scratch_all_steps").at("fall") == 0.0);
}
