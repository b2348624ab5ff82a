// The suite's settings loader (settings.json). Settings that load are within the documented
// limits and survive a save and a reload unchanged.

#include <string>

#include "fuzz_support.hpp"
#include "ui/settings.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    ui::Settings settings;
    try {
        settings = ui::settingsFromJson(std::string(fuzz::asText(data, size)));
    } catch (const std::runtime_error& error) {
        FUZZ_CHECK(error.what()[0] != '\0');
        return 0;
    }
    FUZZ_CHECK(settings.window_width >= 640 && settings.window_width <= 16384);
    FUZZ_CHECK(settings.window_height >= 480 && settings.window_height <= 16384);
    FUZZ_CHECK(settings.ui_scale == 0.0f ||
               (settings.ui_scale >= 0.5f && settings.ui_scale <= 4.0f));
    FUZZ_CHECK(settings.recent_files.size() <= ui::Settings::kMaxRecent);
    const std::string saved = ui::settingsToJson(settings);
    ui::Settings reloaded;
    try {
        reloaded = ui::settingsFromJson(saved);
    } catch (const std::runtime_error& error) {
        std::fprintf(stderr, "saved settings do not load: %s\n", error.what());
        std::abort();
    }
    FUZZ_CHECK(reloaded == settings);
    return 0;
}
