#pragma once
// The muscle rig: named channels (linear, sphincter and sheet muscles, the jaw, and the rigid
// head and eye movements of FACS AU 51-58 and 61-64), their geometry on the face mesh, and named
// landmarks. Loaded from data/face/rig.json.
//
// Everything is keyed by channel name; a channel's index is only its position in this rig and
// must not be stored in files. A Rig is immutable after loading and safe to share between threads.

#include <cstddef>
#include <filesystem>
#include <glm/vec3.hpp>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::face {

class Mesh;

enum class ChannelKind { Linear, Sphincter, Sheet, Jaw, Head, Eyes };

std::string_view kindName(ChannelKind kind);

/// A Waters linear muscle: a cone from the bone attachment (tail) through the skin insertion
/// (head). Vertices inside the cone and within `fall_end` of the tail are pulled towards it.
struct LinearMuscle {
    glm::vec3 head{};      ///< skin end (insertion)
    glm::vec3 tail{};      ///< bone end (attachment)
    float fall_start{};    ///< Rs: radial factor rises to 1 at this distance from the tail
    float fall_end{};      ///< Rf: radial factor falls to 0 at this distance
    float zone_degrees{};  ///< half-angle of the cone of influence
    float strength{};      ///< displacement in mesh units (cm) at activation 1, on the axis
};

/// A sphincter on an ellipse. Mouth mode converges towards the centre and pushes forwards;
/// eye mode converges towards the lid slit and never crosses it: the major axis, or, with
/// slit ends given, the parabola through the centre and both ends (the canthi), held level
/// beyond them.
struct SphincterMuscle {
    enum class Mode { Mouth, Eye };
    Mode mode{Mode::Mouth};
    glm::vec3 centre{};
    glm::vec3 major_axis{1, 0, 0};  ///< unit, along the mouth or the lid slit
    glm::vec3 normal{0, 0, 1};      ///< unit, out of the face
    float semi_major{};             ///< lx
    float semi_minor{};             ///< ly
    float depth{};            ///< vertices further than this from the ellipse plane are ignored
    float strength{};         ///< mouth: fraction of the way to the centre at activation 1
    float push{};             ///< mouth: forward push in cm at activation 1
    float upper_reach{};      ///< eye: cm the upper side travels at activation 1 (negative opens)
    float lower_reach{};      ///< eye: cm the lower side travels at activation 1
    bool curved_slit{false};  ///< eye: the slit runs through slit_start and slit_end
    glm::vec3 slit_start{};   ///< eye: one end of the slit (a canthus)
    glm::vec3 slit_end{};     ///< eye: the other end
};

/// A sheet muscle: parallel fibres over a rectangle, all pulling one way.
struct SheetMuscle {
    glm::vec3 origin{};  ///< one end of the attachment edge
    glm::vec3 edge{};    ///< the other end of the attachment edge
    glm::vec3 pull{};    ///< unit fibre direction the skin is pulled along
    float fall_start{};  ///< along the fibres: full effect up to here
    float fall_end{};    ///< along the fibres: no effect past here
    float depth{};       ///< vertices further than this from the sheet plane are ignored
    float strength{};    ///< cm at activation 1
};

/// Jaw rotation about a horizontal pivot axis, with smooth per-vertex weights.
struct JawRotation {
    glm::vec3 pivot{};
    glm::vec3 axis{1, 0, 0};
    float max_degrees{};       ///< rotation at activation 1
    float lip_corner_x{};      ///< |x| of the mouth corners
    float lip_ramp{};          ///< below the mouth line, weight reaches 1 over this distance
    float cheek_ramp{};        ///< the same past the corners, where skin stretches over more
    float corner_blend{2.0f};  ///< |x| past the corners over which the ramp widens to cheek_ramp
    /// The lip corners (the ends of the closed mouth line) take this weight, and within
    /// corner_radius of them every weight blends towards it: the commissures move part of the way
    /// with the jaw and the opening tapers to them, as lips do, instead of tearing open to the
    /// corner. corner_radius 0 leaves the corners still and the weights as above.
    float corner_weight{0.0f};
    float corner_radius{0.0f};
    float fade_start_x{};  ///< lateral fade of the weight towards the ears
    float fade_end_x{};
    std::vector<float> mouth_line_x;  ///< ascending |x| samples of the closed mouth line
    std::vector<float> mouth_line_y;
    std::vector<int> follow_vertices;  ///< always weight 1 (the lower lip's inner three rings)
    std::vector<int> anchor_vertices;  ///< always weight 0 (upper inner lip, corners)
    std::map<std::string, float> part_weights;  ///< fixed weight for a whole mesh part
};

/// A rigid movement of the whole head (kind "head") or of both eyes (kind "eyes"). Conventions,
/// all in the subject's own frame: yaw > 0 turns towards the subject's left, pitch > 0 is up,
/// roll > 0 tilts the crown towards the left shoulder, forward > 0 juts the head forward.
struct RigidMotion {
    enum class Axis { Yaw, Pitch, Roll, Forward };
    Axis axis{Axis::Yaw};
    float amount{};  ///< at activation 1: degrees (yaw, pitch, roll) or cm (forward), signed
};

std::string_view axisName(RigidMotion::Axis axis);

/// Which side of the closed mouth a channel may move, so a muscle can act on one lip even though
/// the lips touch at rest. The weight is the jaw's own per-vertex weight (1 on the lower lip).
enum class MouthMask { None, Upper, Lower };

/// A point of a channel given relative to a named landmark of the mesh instead of in coordinates:
/// it lands at the landmark's position plus `offset` times the mesh's scale (see Rig::place).
struct Attachment {
    std::string landmark;
    glm::vec3 offset{0.0f};  ///< cm on the reference face
};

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
    RigidMotion motion;  ///< head and eyes channels
    /// Points given by landmark, by field name ("tail", "head", "centre", "origin", "edge",
    /// "pivot"); resolved into the fields above by Rig::place.
    std::map<std::string, Attachment> attachments;
    /// Jaw vertex lists and the mouth line given by landmark name ("follow_vertices",
    /// "anchor_vertices", "mouth_line"); resolved by Rig::place.
    std::map<std::string, std::string> landmark_sets;
};

/// Parts of a whole head that no muscle moves directly (cranium, neck, hair) but that must stay
/// joined to the face: each of their vertices near the face follows the displacement of the
/// nearest face vertices on the seam, fading to none at `radius` from it.
struct SeamFollowers {
    std::vector<std::string>
        parts;  ///< mesh parts that follow; empty when the mesh is a face alone
    std::string anchor_part{"skin"};  ///< the part they follow
    float radius{3.5f};               ///< cm from the seam where following has faded out
};

/// How the head turns on the neck (rig "head_motion"). A two-joint chain, so the head does not
/// swivel on a stick: the head joint (near the atlas, below the ears) takes 1 - neck_share of a
/// rotation and the neck joint (at the collar) the rest. Each vertex takes the head joint's
/// rotation by a weight that rises across the upper neck along `blend_axis` (tilted so it passes
/// under the chin in front and under the skull at the back), and the neck joint's by a weight that
/// rises in height above the neck pivot, 0 at the collar, so the collar stays still.
struct HeadMotion {
    bool present{false};
    glm::vec3 head_pivot{};
    glm::vec3 neck_pivot{};
    glm::vec3 blend_axis{0, 1, 0};  ///< unit
    float neck_share{0.35f};
    float head_blend_start{}, head_blend_end{};     ///< cm along blend_axis from the head pivot
    float neck_blend_start{}, neck_blend_end{};     ///< cm above the neck pivot
    std::map<std::string, Attachment> attachments;  ///< "head_pivot", "neck_pivot"
};

/// One eye of "eye_motion": its eyeball part (rotated about the part's centre) and the landmarks
/// of its slit (corners for the lid region, lid margins for how open the eye is).
struct EyeOfMotion {
    std::string part;
    std::string inner_corner, outer_corner, upper_lid, lower_lid;  ///< landmark names
};

/// How the eyes turn and the lids follow their pitch (rig "eye_motion"). The skin round each eye
/// slides on the arc the slit would take about the eyeball's horizontal axis, by follow x pitch,
/// the upper lid more than the lower as real lids do; the closer the lids are to shut, the more the
/// lower lid follows like the upper, so a closed eye looking down never crosses its lids.
struct EyeMotion {
    std::vector<EyeOfMotion> eyes;
    /// The parts whose vertices in front of each eye slide with its lids: the skin, and the
    /// lining of the sockets behind the lid margins ("lid_parts"; a rig may give one "lid_part").
    std::vector<std::string> lid_parts{"skin"};
    float upper_lid_follow{0.85f};
    float lower_lid_follow{0.35f};
    float lid_reach_above{1.5f};  ///< cm above the slit where the lid's following has faded out
    float lid_reach_below{1.2f};
};

/// One crease pattern of the skin (forehead lines, crow's feet, ...): a height map in one colour
/// component of a wrinkle texture, shown in proportion to the activation of the muscles that
/// make it, on each side of the face separately.
struct WrinkleLayer {
    std::string name;
    int texture{0};    ///< index into Wrinkles::textures
    int component{0};  ///< 0..3: the texture's r, g, b or a
    /// (channel index, gain) of each driving muscle on the subject's left and right half. A
    /// driver named without a side ("Frontalis_Inner") means Left_/Right_ when the rig has them,
    /// else the one channel for both halves.
    std::vector<std::pair<std::size_t, float>> left, right;
};

/// Activation-driven wrinkle shading: the textures (relative to the rig's folder) and layers.
struct Wrinkles {
    static constexpr std::size_t kMaxLayers = 8;  ///< 2 textures x 4 components
    std::vector<std::string> textures;
    std::vector<WrinkleLayer> layers;
    float depth{0.06f};  ///< cm of relief at full weight (the renderer's bump scale)
};

/// Thrown for a rig file that cannot be used; the message names the file and the field.
class RigError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

class Rig {
  public:
    /// Reads and validates a rig file, and the landmark file it names (relative to its folder).
    /// Throws RigError naming the file and the field.
    static Rig load(const std::filesystem::path& path);
    /// Parses rig JSON text; `origin` names the source in error messages.
    static Rig parse(std::string_view json_text, const std::string& origin);

    const std::vector<Channel>& channels() const { return channels_; }
    std::size_t channelCount() const { return channels_.size(); }
    std::optional<std::size_t> channelIndex(std::string_view name) const;
    const Channel& channel(std::size_t index) const { return channels_.at(index); }

    /// The mesh file the rig was authored for, relative to the rig file's folder.
    const std::string& meshFile() const { return mesh_file_; }

    /// Named landmarks: name -> vertex index in the face mesh (the first vertex of a landmark
    /// that is the mean of several).
    const std::map<std::string, int>& landmarks() const { return landmarks_; }
    /// Every landmark's vertices (one, or several whose mean it is).
    const std::map<std::string, std::vector<int>>& landmarkVertices() const {
        return landmark_sets_;
    }
    /// Vertex index of a landmark; throws std::out_of_range naming it when absent.
    int landmark(std::string_view name) const;
    /// The landmark file this rig was read with ("" when its landmarks are inline or absent).
    const std::string& landmarkFile() const { return landmark_file_; }

    /// Lands every attachment on `mesh`: each point becomes its landmark's position (the mean of
    /// its vertices) plus its offset times the scale, and every length of every channel
    /// (fall-offs, ellipse axes, depths, strengths, reaches, ramps, the followers' radius, the
    /// head's blends and forward movement, the lids' reaches) is
    /// multiplied by the scale.
    /// The scale is the distance between the two landmarks named by "scale_landmarks" on this
    /// mesh over "reference_span" (1 when the rig gives none). Idempotent per rig: a placed rig
    /// is placed again from its unplaced copy. Throws RigError naming a missing landmark.
    void place(const Mesh& mesh);
    /// Whether every attachment has been resolved (always true for a rig without attachments).
    bool placed() const { return placed_; }
    /// The scale the last place() used (1 before).
    float placementScale() const { return scale_; }

    /// The wrinkle layers (none when the rig has no "wrinkles").
    const Wrinkles& wrinkles() const { return wrinkles_; }
    /// Each layer's weight 0..1 for these activations (rig order): left, right, left, right...
    /// Throws std::invalid_argument when `activations` does not hold one value per channel.
    std::vector<float> wrinkleWeights(std::span<const float> activations) const;

    /// How the rest of the head follows the face (no parts when the mesh is a face alone).
    const SeamFollowers& followers() const { return followers_; }
    /// The head-on-neck chain (present false when the rig has none: head channels then do
    /// nothing) and the eyes (no eyes: eye channels do nothing).
    const HeadMotion& headMotion() const { return head_motion_; }
    const EyeMotion& eyeMotion() const { return eye_motion_; }

    /// Checks every vertex reference against a mesh; throws RigError when one is out of range.
    void validateAgainst(const Mesh& mesh) const;

  private:
    std::vector<Channel> channels_;
    SeamFollowers followers_;
    HeadMotion head_motion_;
    HeadMotion unplaced_head_motion_;
    EyeMotion eye_motion_;
    EyeMotion unplaced_eye_motion_;
    Wrinkles wrinkles_;
    std::map<std::string, int> landmarks_;
    std::map<std::string, std::vector<int>> landmark_sets_;
    std::string mesh_file_{"face.obj"};
    std::string landmark_file_;
    std::vector<std::string> scale_landmarks_;  ///< two landmark names, or none
    float reference_span_{0.0f};
    bool placed_{true};
    float scale_{1.0f};
    std::vector<Channel> unplaced_;  ///< the channels as read, for placing again
    float unplaced_followers_radius_{3.5f};

    void readLandmarks(const nlohmann::json& landmarks, const std::string& origin,
                       const std::string& field);
};

}  // namespace facsimile::face
