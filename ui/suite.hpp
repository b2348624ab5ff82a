#pragma once
// The tool suite: a GLFW window with Dear ImGui, dock zones around the face viewport and one
// panel per file. Runs on the calling (main) thread until the window closes.

#include <string>

namespace facsimile::ui {

struct SuiteOptions {
    int quit_after_frames = -1;  ///< > 0: draw this many frames, then exit (smoke tests)
    std::string screenshot;      ///< with quit_after_frames: save the whole window here first
    std::string expression;      ///< compose this expression (name or AUs) on start
    bool stream = false;         ///< press START on the Network panel at once (demo server)
    std::string stream_source;   ///< the demo server's source file; empty: six basic expressions
    std::string stream_mode;     ///< the stream mode the player offers; empty: the saved one
    std::string connect;         ///< "[HOST:]PORT": START on a remote server at once
};

/// Returns the process exit code: 0 on a normal close, 1 when no window can be opened (the
/// reason is printed, with how to get a display).
int runSuite(const SuiteOptions& options);

}  // namespace facsimile::ui
