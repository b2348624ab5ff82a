// doctest's main, plus skipping: a test case that finds what it needs absent calls
// facsimile::test::skip(reason) (tests/skip.hpp) and returns. When every test case that ran was
// skipped, the executable exits with kSkipReturnCode, which ctest reports as "Skipped"
// (SKIP_RETURN_CODE in tests/CMakeLists.txt); a whole-suite run still exits 0 or 1 as usual.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <atomic>
#include <cstdio>

#include "skip.hpp"

namespace {

std::atomic<int> g_started{0};
std::atomic<int> g_skipped{0};

struct CountingListener : doctest::IReporter {
    explicit CountingListener(const doctest::ContextOptions&) {}
    void report_query(const doctest::QueryData&) override {}
    void test_run_start() override {}
    void test_run_end(const doctest::TestRunStats&) override {}
    void test_case_start(const doctest::TestCaseData&) override { ++g_started; }
    void test_case_reenter(const doctest::TestCaseData&) override {}
    void test_case_end(const doctest::CurrentTestCaseStats&) override {}
    void test_case_exception(const doctest::TestCaseException&) override {}
    void subcase_start(const doctest::SubcaseSignature&) override {}
    void subcase_end() override {}
    void log_assert(const doctest::AssertData&) override {}
    void log_message(const doctest::MessageData&) override {}
    void test_case_skipped(const doctest::TestCaseData&) override {}
};
REGISTER_LISTENER("facsimile-skip-counter", 1, CountingListener);

}  // namespace

namespace facsimile::test {

void skip(const std::string& reason) {
    ++g_skipped;
    MESSAGE("SKIPPED: " << reason);
}

}  // namespace facsimile::test

int main(int argc, char** argv) {
    doctest::Context context(argc, argv);
    const int result = context.run();
    if (context.shouldExit()) return result;
    if (result == 0 && g_started > 0 && g_skipped >= g_started) {
        std::printf("every test case that ran was skipped\n");
        return facsimile::test::kSkipReturnCode;
    }
    return result;
}
