#pragma once
// The muscle rig: named channels (linear, sphincter and sheet muscles, and the jaw), their
// geometry on the face mesh, and named landmarks. Loaded from data/face/rig.json.
//
// Everything is keyed by channel name; a channel's index is only its position in this rig and
// must not be stored in files. A Rig is immutable after loading and safe to share between threads.

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace facsimile::face {

class Mesh;

enum class ChannelKind { Linear, Sphincter, Sheet, Jaw };

std::string_view kindName(ChannelKind kind);

/// A Waters linear muscle: a cone from the bone attachment (tail) through the skin insertion
/// (head). Vertices inside the cone and within `fall_end` of the tail are pulled towards it.
struct LinearMuscle {
    glm::vec3 head{};     ///< skin end (insertion)
    glm::vec3 tail{};     ///< bone end (attachment)
    float fall_start{};   ///< Rs: radial factor rises to 1 at this distance from the tail
    float fall_end{};     ///< Rf: radial factor falls to 0 at this distance
    float zone_degrees{}; ///< half-angle of the cone of influence
    float strength{};     ///< displacement in mesh units (cm) at activation 1, on the axis
};

/// A sphincter on an ellipse. Mouth mode converges towards the centre and pushes forwards;
/// eye mode converges towards the major axis (the lid slit) and never crosses it.
struct SphincterMuscle {
    enum class Mode { Mouth, Eye };
    Mode mode{Mode::Mouth};
    glm::vec3 centre{};
    glm::vec3 major_axis{1, 0, 0};  ///< unit, along the mouth or the lid slit
    glm::vec3 normal{0, 0, 1};      ///< unit, out of the face
    float semi_major{};             ///< lx
    float semi_minor{};             ///< ly
    float depth{};                  ///< vertices further than this from the ellipse plane are ignored
    float strength{};               ///< mouth: fraction of the way to the centre at activation 1
    float push{};                   ///< mouth: forward push in cm at activation 1
    float upper_reach{};            ///< eye: cm the upper side travels at activation 1 (negative opens)
    float lower_reach{};            ///< eye: cm the lower side travels at activation 1
};

/// A sheet muscle: parallel fibres over a rectangle, all pulling one way.
struct SheetMuscle {
    glm::vec3 origin{};       ///< one end of the attachment edge
    glm::vec3 edge{};         ///< the other end of the attachment edge
    glm::vec3 pull{};         ///< unit fibre direction the skin is pulled along
    float fall_start{};       ///< along the fibres: full effect up to here
    float fall_end{};         ///< along the fibres: no effect past here
    float depth{};            ///< vertices further than this from the sheet plane are ignored
    float strength{};         ///< cm at activation 1
};

/// Jaw rotation about a horizontal pivot axis, with smooth per-vertex weights.
struct JawRotation {
    glm::vec3 pivot{};
    glm::vec3 axis{1, 0, 0};
    float max_degrees{};          ///< rotation at activation 1
    float lip_corner_x{};         ///< |x| of the mouth corners
    float lip_ramp{};             ///< below the mouth line, weight reaches 1 over this distance
    float cheek_ramp{};           ///< the same past the corners, where skin stretches over more
    float fade_start_x{};         ///< lateral fade of the weight towards the ears
    float fade_end_x{};
    std::vector<float> mouth_line_x;  ///< ascending |x| samples of the closed mouth line
    std::vector<float> mouth_line_y;
    std::vector<int> follow_vertices;  ///< always weight 1 (lower inner lip)
    std::vector<int> anchor_vertices;  ///< always weight 0 (upper inner lip, corners)
    std::map<std::string, float> part_weights;  ///< fixed weight for a whole mesh part
};

/// Which side of the closed mouth a channel may move, so a muscle can act on one lip even though
/// the lips touch at rest. The weight is the jaw's own per-vertex weight (1 on the lower lip).
enum class MouthMask { None, Upper, Lower };

struct Channel {
    std::string name;
    ChannelKind kind{ChannelKind::Linear};
    float min_value{0};
    float max_value{1};
    std::string description;
    std::vector<std::string> parts{"skin"};  ///< mesh parts the channel may move
    MouthMask mask{MouthMask::None};
    LinearMuscle linear;
    SphincterMuscle sphincter;
    SheetMuscle sheet;
    JawRotation jaw;
};

/// Thrown for a rig file that cannot be used; the message names the file and the field.
class RigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class Rig {
public:
    /// Reads and validates a rig file. Throws RigError naming the file and the field.
    static Rig load(const std::filesystem::path& path);
    /// Parses rig JSON text; `origin` names the source in error messages.
    static Rig parse(std::string_view json_text, const std::string& origin);

    const std::vector<Channel>& channels() const { return channels_; }
    std::size_t channelCount() const { return channels_.size(); }
    std::optional<std::size_t> channelIndex(std::string_view name) const;
    const Channel& channel(std::size_t index) const { return channels_.at(index); }

    /// The mesh file the rig was authored for, relative to the rig file's folder.
    const std::string& meshFile() const { return mesh_file_; }

    /// Named landmarks: name -> vertex index in the face mesh.
    const std::map<std::string, int>& landmarks() const { return landmarks_; }
    /// Vertex index of a landmark; throws std::out_of_range naming it when absent.
    int landmark(std::string_view name) const;

    /// Checks every vertex reference against a mesh; throws RigError when one is out of range.
    void validateAgainst(const Mesh& mesh) const;

private:
    std::vector<Channel> channels_;
    std::map<std::string, int> landmarks_;
    std::string mesh_file_{"face.obj"};
};

}  // namespace facsimile::face
