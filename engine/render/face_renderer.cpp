#include "render/face_renderer.hpp"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "face/head_motion.hpp"
#include "face/occlusion.hpp"
#include "render/image_io.hpp"

namespace facsimile::render {
namespace {

// The mesh parts (face.obj groups) inside the mouth and lining the eye sockets: shaded by their
// vertex colours alone.
constexpr const char* kInteriorParts[] = {"mouth_cavity", "tongue", "eye_socket_left",
                                          "eye_socket_right"};

// Towards the key light in view space: above and to the right of the camera, as a portrait's
// main light stands. It keeps its place beside the camera as the camera orbits.
const glm::vec3 kKeyDirection = glm::normalize(glm::vec3(0.45f, 0.55f, 0.70f));
// The shadow map's side in texels: over the ~36 cm a head and neck span, 0.35 mm a texel.
constexpr int kShadowMapSize = 1024;
// The penumbra's radius, cm: a soft box's shadow, not a bare bulb's.
constexpr float kShadowPenumbraCm = 0.25f;

constexpr const char* kFaceVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
layout(location = 3) in vec2 a_uv;
layout(location = 4) in float a_heat;
layout(location = 5) in float a_material;  // 1 textured skin, 0 vertex-coloured, -1 eyeball
layout(location = 6) in float a_open;      // ambient occlusion: the share of the sky left open
uniform mat4 u_view;
uniform mat4 u_projection;
uniform mat4 u_light;          // world to the key light's shadow map (0..1 in x, y and depth)
uniform float u_normal_offset; // cm the shadow lookup moves out along the normal (no acne)
out vec3 v_position;
out vec3 v_normal;
out vec3 v_light_position;
out vec3 v_colour;
out vec2 v_uv;
out float v_heat;
out float v_material;
out float v_open;
void main() {
    v_material = a_material;
    v_open = a_open;
    vec4 view_position = u_view * vec4(a_position, 1.0);
    v_position = view_position.xyz;
    v_normal = mat3(u_view) * a_normal;
    v_colour = a_colour;
    v_uv = a_uv;
    v_heat = a_heat;
    v_light_position = (u_light * vec4(a_position + a_normal * u_normal_offset, 1.0)).xyz;
    gl_Position = u_projection * view_position;
}
)";

// Skin: wrapped diffuse (a cheap stand-in for light scattering under the skin), a soft
// specular, a cool rim light; linear lighting with gamma at the end. Eyeballs (v_material -1)
// take a small sharp catchlight instead of the skin's sheen and rim. The inside of the mouth
// (v_material -2 to -3) takes no rim light and the key's highlight only as far as light reaches
// in: the lips and cheeks hide it, and lit like skin its back wall shows a glassy streak and the
// tongue a blue edge.
constexpr const char* kFaceFragment = R"(#version 330 core
in vec3 v_position;
in vec3 v_normal;
in vec3 v_colour;
in vec2 v_uv;
in float v_heat;
in float v_material;
in float v_open;
in vec3 v_light_position;
uniform int u_occlusion;  // 1: shade by v_open; 0: every point open to the sky
uniform vec3 u_key_dir;   // towards the key light, view space (it keeps its place by the camera)
uniform int u_shadows;    // 1: the key light casts shadows (u_shadow_map)
uniform sampler2DShadow u_shadow_map;
uniform float u_shadow_softness;  // the penumbra's radius in shadow-map units
uniform sampler2D u_skin;         // colour; alpha is 1 - the opacity of a shut eye's lashes
uniform vec2 u_shut_lashes;       // how far they show: (the subject's right half, left half)
uniform sampler2D u_wrinkles[2];
uniform vec4 u_wrinkle_left[2];   // weight of each layer on the subject's left half (u > 0.5)
uniform vec4 u_wrinkle_right[2];
uniform float u_wrinkle_depth;    // cm of relief at weight 1
uniform int u_wrinkle_active[2]; // 1 where a texture has a layer with weight above zero
uniform int u_heat_map;
uniform int u_flat_colour;
uniform vec3 u_colour;
out vec4 frag_colour;
vec3 heatRamp(float t) {
    return clamp(vec3(1.6 * t, 1.6 * t * (1.0 - t) * 2.0, 1.0 - 1.8 * t), 0.0, 1.0);
}
// Relief of the active creases at uv, in cm: each layer's height map (0.5 = flat) times its
// weight on this side of the face, blended across the midline. A texture none of whose layers
// is active is not sampled.
float wrinkleHeight(vec2 uv) {
    float side = smoothstep(0.49, 0.51, uv.x);
    float h = 0.0;
    if (u_wrinkle_active[0] == 1) h += dot(texture(u_wrinkles[0], uv) - 0.5, mix(u_wrinkle_right[0], u_wrinkle_left[0], side));
    if (u_wrinkle_active[1] == 1) h += dot(texture(u_wrinkles[1], uv) - 0.5, mix(u_wrinkle_right[1], u_wrinkle_left[1], side));
    return 2.0 * h * u_wrinkle_depth;
}
// How much of the key light reaches this point: 12 taps of the shadow map on a disc, each a
// hardware 2x2 comparison, so the edge is the soft penumbra of a large light near the camera, not
// a hard line. (Nearest taps, or four, cost a software rasteriser less but draw steps and streaks.)
float keyVisibility() {
    const vec2 disc[12] = vec2[](vec2(-0.326, -0.406), vec2(-0.840, -0.074), vec2(-0.696, 0.457),
                                 vec2(-0.203, 0.621), vec2(0.962, -0.195), vec2(0.473, -0.480),
                                 vec2(0.519, 0.767), vec2(0.185, -0.893), vec2(0.507, 0.064),
                                 vec2(0.896, 0.412), vec2(-0.322, -0.933), vec2(-0.792, -0.598));
    float lit = 0.0;
    for (int i = 0; i < 12; ++i)
        lit += texture(u_shadow_map, vec3(v_light_position.xy + disc[i] * u_shadow_softness, v_light_position.z));
    return lit / 12.0;
}
void main() {
    if (u_flat_colour == 1) { frag_colour = vec4(u_colour, 1.0); return; }
    // Textured skin blends into vertex-coloured parts across the triangles that join them.
    // A shut eye's upper lashes hang over its lower lid; open, they stand above the lid margin
    // (painted in the colour). The lash colour is the texture script's (make_face_asset.py).
    vec4 skin = texture(u_skin, v_uv);
    float shut_lashes = (1.0 - skin.a) * (v_uv.x > 0.5 ? u_shut_lashes.y : u_shut_lashes.x);
    vec3 skin_colour = mix(skin.rgb, vec3(0.16, 0.11, 0.09), shut_lashes);
    vec3 albedo = mix(v_colour, skin_colour, clamp(v_material, 0.0, 1.0));
    albedo = pow(albedo, vec3(2.2));
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    if ((u_wrinkle_active[0] == 1 || u_wrinkle_active[1] == 1) && v_material > 0.999) {
        // Bump mapping without tangents (surface gradient from screen-space derivatives): the
        // height's change across a pixel, taken by the derivative instructions on one sample,
        // is carried to the surface by the derivatives of the position. One sample per texture
        // keeps llvmpipe at the suite's frame rate; 4x multisampling smooths the steps.
        float h = wrinkleHeight(v_uv);
        float dhdx = dFdx(h), dhdy = dFdy(h);
        vec3 dpdx = dFdx(v_position), dpdy = dFdy(v_position);
        vec3 r1 = cross(dpdy, n), r2 = cross(n, dpdx);
        float det = dot(dpdx, r1);
        if (abs(det) > 1e-12) {
            vec3 gradient = sign(det) * (dhdx * r1 + dhdy * r2);
            n = normalize(abs(det) * n - gradient);
        }
        // The floor of a crease catches less light.
        albedo *= 1.0 - clamp(-h / u_wrinkle_depth, 0.0, 1.0) * 0.28;
    }
    vec3 view_dir = normalize(-v_position);
    vec3 key_dir = u_key_dir;
    vec3 fill_dir = normalize(vec3(-0.6, 0.1, 0.5));
    vec3 rim_dir = normalize(vec3(0.0, 0.3, -1.0));
    float wrap = 0.35;
    float key = max((dot(n, key_dir) + wrap) / (1.0 + wrap), 0.0);
    if (u_shadows == 1) {
        // A surface turned from the key is lit by the wrap alone, which stands for light
        // scattered under the skin; it is not shadowed by itself, so the shadow fades in only
        // where the surface faces the light.
        float facing = smoothstep(-0.05, 0.2, dot(normalize(v_normal), key_dir));
        if (facing > 0.0) key *= mix(1.0, keyVisibility(), facing);
    }
    float fill = max(dot(n, fill_dir), 0.0);
    float rim = pow(1.0 - max(dot(n, view_dir), 0.0), 3.0) * max(dot(n, rim_dir) + 0.6, 0.0);
    vec3 half_dir = normalize(key_dir + view_dir);
    float specular = pow(max(dot(n, half_dir), 0.0), 40.0) * 0.12;
    // What hides the sky from a point (v_open, worked out on the rest shape) hides the ambient
    // light and the broad fill from it, and the key in part: a hollow's walls shade it from a
    // soft light beside the camera too, so eye sockets, nostrils, the lips' meeting line and the
    // fold under the jaw darken as they do in a photograph.
    float open = u_occlusion == 1 ? v_open : 1.0;
    vec3 light = vec3(1.0, 0.96, 0.90) * key * 1.05 * mix(1.0, open, 0.6) +
                 (vec3(0.55, 0.62, 0.75) * fill * 0.35 + vec3(0.25, 0.22, 0.22)) * open;
    if (v_material < -1.5) {
        // Inside the mouth: the rim light is behind the head, and the key light reaches in as far
        // as the vertex colours say (their share of the part's brightest, carried as -2 - share).
        float reach = clamp(-2.0 - v_material, 0.0, 1.0);
        specular *= reach * reach * reach;
        rim = 0.0;
    } else if (v_material < -0.5) {
        // The wet cornea mirrors a soft box a little above and right of the camera, as in a
        // portrait: without it the eyes look painted on.
        vec3 catch_half = normalize(normalize(vec3(0.3, 0.35, 1.0)) + view_dir);
        specular = pow(max(dot(n, catch_half), 0.0), 900.0) * 1.5;
        rim = 0.0;
    }
    // Lashes are matte hair: no sheen, and no rim where the lower lid turns up under a shut one.
    float hair = shut_lashes * clamp(v_material, 0.0, 1.0);
    specular *= 1.0 - hair;
    rim *= 1.0 - hair;
    vec3 colour = albedo * light + vec3(specular) + vec3(0.35, 0.45, 0.6) * rim * 0.25;
    if (!gl_FrontFacing) colour *= 0.45;
    if (u_heat_map == 1 && v_heat > 0.001) colour = mix(colour, pow(heatRamp(v_heat), vec3(2.2)), 0.75 * sqrt(v_heat));
    frag_colour = vec4(pow(colour, vec3(1.0 / 2.2)), 1.0);
}
)";

// The key light's depth, seen from the light: the shadow map.
constexpr const char* kShadowVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_light;
void main() { gl_Position = u_light * vec4(a_position, 1.0); }
)";

constexpr const char* kShadowFragment = R"(#version 330 core
void main() {}
)";

constexpr const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_colour;
uniform mat4 u_view;
uniform mat4 u_projection;
out vec3 v_colour;
void main() {
    v_colour = a_colour;
    gl_Position = u_projection * u_view * vec4(a_position, 1.0);
}
)";

constexpr const char* kLineFragment = R"(#version 330 core
in vec3 v_colour;
out vec4 frag_colour;
void main() { frag_colour = vec4(v_colour, 1.0); }
)";

constexpr const char* kBackgroundVertex = R"(#version 330 core
out float v_height;
void main() {
    vec2 corners[3] = vec2[](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
    v_height = corners[gl_VertexID].y * 0.5 + 0.5;
    gl_Position = vec4(corners[gl_VertexID], 0.999, 1.0);
}
)";

constexpr const char* kBackgroundFragment = R"(#version 330 core
in float v_height;
uniform vec3 u_top;
uniform vec3 u_bottom;
out vec4 frag_colour;
void main() { frag_colour = vec4(mix(u_bottom, u_top, clamp(v_height, 0.0, 1.0)), 1.0); }
)";

GLuint compile(GLenum type, const char* source, const char* name) {
    GLuint shader = glCreateShader(type);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(shader, sizeof log, nullptr, log);
        throw std::runtime_error(std::string("face renderer: the ") + name +
                                 " shader failed: " + log);
    }
    return shader;
}

GLuint link(const char* vertex, const char* fragment, const char* name) {
    GLuint program = glCreateProgram();
    GLuint vs = compile(GL_VERTEX_SHADER, vertex, name);
    GLuint fs = compile(GL_FRAGMENT_SHADER, fragment, name);
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetProgramInfoLog(program, sizeof log, nullptr, log);
        throw std::runtime_error(std::string("face renderer: the ") + name +
                                 " program failed to link: " + log);
    }
    return program;
}

struct LineVertex {
    glm::vec3 position;
    glm::vec3 colour;
};

glm::vec3 kindColour(face::ChannelKind kind) {
    switch (kind) {
        case face::ChannelKind::Linear:
            return {0.95f, 0.35f, 0.30f};
        case face::ChannelKind::Sphincter:
            return {0.35f, 0.75f, 0.95f};
        case face::ChannelKind::Sheet:
            return {0.55f, 0.90f, 0.45f};
        case face::ChannelKind::Jaw:
            return {0.95f, 0.80f, 0.30f};
        case face::ChannelKind::Head:
        case face::ChannelKind::Eyes:
            return {0.80f, 0.55f, 0.95f};
    }
    return glm::vec3(1.0f);
}

void addLine(std::vector<LineVertex>& lines, glm::vec3 a, glm::vec3 b, glm::vec3 colour) {
    lines.push_back({a, colour});
    lines.push_back({b, colour});
}

std::vector<LineVertex> overlayLines(const face::Rig& rig, int selected) {
    std::vector<LineVertex> lines;
    for (std::size_t i = 0; i < rig.channelCount(); ++i) {
        const auto& c = rig.channel(i);
        glm::vec3 colour = static_cast<int>(i) == selected ? glm::vec3(1.0f) : kindColour(c.kind);
        switch (c.kind) {
            case face::ChannelKind::Linear: {
                addLine(lines, c.linear.tail, c.linear.head, colour);
                // A short tick marks the skin end.
                glm::vec3 dir = glm::normalize(c.linear.head - c.linear.tail);
                glm::vec3 side = glm::normalize(glm::cross(dir, glm::vec3(0, 0, 1))) * 0.25f;
                addLine(lines, c.linear.head - side, c.linear.head + side, colour);
                break;
            }
            case face::ChannelKind::Sphincter: {
                const auto& s = c.sphincter;
                glm::vec3 minor = glm::normalize(glm::cross(s.normal, s.major_axis));
                constexpr int kSegments = 48;
                for (int k = 0; k < kSegments; ++k) {
                    float a0 = 2.0f * std::numbers::pi_v<float> * k / kSegments;
                    float a1 = 2.0f * std::numbers::pi_v<float> * (k + 1) / kSegments;
                    auto point = [&](float a) {
                        return s.centre + s.major_axis * (s.semi_major * std::cos(a)) +
                               minor * (s.semi_minor * std::sin(a));
                    };
                    addLine(lines, point(a0), point(a1), colour);
                }
                if (s.mode == face::SphincterMuscle::Mode::Eye) {
                    addLine(lines, s.centre - s.major_axis * s.semi_major,
                            s.centre + s.major_axis * s.semi_major, colour * 0.7f);
                }
                break;
            }
            case face::ChannelKind::Sheet: {
                const auto& s = c.sheet;
                glm::vec3 along = s.edge - s.origin;
                glm::vec3 edge_dir = glm::normalize(along);
                glm::vec3 fibre =
                    glm::normalize(-s.pull - glm::dot(-s.pull, edge_dir) * edge_dir) * s.fall_end;
                addLine(lines, s.origin, s.edge, colour);
                addLine(lines, s.edge, s.edge + fibre, colour);
                addLine(lines, s.edge + fibre, s.origin + fibre, colour);
                addLine(lines, s.origin + fibre, s.origin, colour);
                for (int k = 1; k < 4; ++k) {
                    glm::vec3 start = s.origin + along * (k / 4.0f);
                    addLine(lines, start, start + fibre, colour * 0.6f);
                }
                break;
            }
            case face::ChannelKind::Jaw: {
                const auto& j = c.jaw;
                addLine(lines, j.pivot - j.axis * 8.0f, j.pivot + j.axis * 8.0f, colour);
                addLine(lines, j.pivot - glm::vec3(0, 0.4f, 0), j.pivot + glm::vec3(0, 0.4f, 0),
                        colour);
                break;
            }
            case face::ChannelKind::Head:
            case face::ChannelKind::Eyes:
                break;  // drawn once below, not per channel
        }
    }
    // The head's two joints: a cross at each pivot, joined like the neck they span.
    if (const face::HeadMotion& head = rig.headMotion(); head.present) {
        const glm::vec3 colour = kindColour(face::ChannelKind::Head);
        for (const glm::vec3& pivot : {head.head_pivot, head.neck_pivot}) {
            addLine(lines, pivot - glm::vec3(0.6f, 0, 0), pivot + glm::vec3(0.6f, 0, 0), colour);
            addLine(lines, pivot - glm::vec3(0, 0.6f, 0), pivot + glm::vec3(0, 0.6f, 0), colour);
        }
        addLine(lines, head.neck_pivot, head.head_pivot, colour * 0.7f);
    }
    return lines;
}

}  // namespace

struct FaceRenderer::Gl {
    GLuint face_program = 0, line_program = 0, background_program = 0, shadow_program = 0;
    GLuint shadow_fbo = 0, shadow_texture = 0;
    GLuint face_vao = 0, position_vbo = 0, normal_vbo = 0, colour_vbo = 0, uv_vbo = 0, heat_vbo = 0,
           ebo = 0;
    GLuint material_vbo = 0, open_vbo = 0;
    GLuint line_vao = 0, line_vbo = 0;
    GLuint background_vao = 0;
    GLuint skin_texture = 0;
    GLuint wrinkle_textures[2] = {0, 0};
    int wrinkle_count = 0;
    GLsizei index_count = 0;

    ~Gl() {
        glDeleteProgram(face_program);
        glDeleteProgram(line_program);
        glDeleteProgram(background_program);
        glDeleteProgram(shadow_program);
        glDeleteFramebuffers(1, &shadow_fbo);
        glDeleteTextures(1, &shadow_texture);
        GLuint buffers[] = {position_vbo, normal_vbo, colour_vbo,   uv_vbo,  heat_vbo,
                            ebo,          line_vbo,   material_vbo, open_vbo};
        glDeleteBuffers(9, buffers);
        GLuint arrays[] = {face_vao, line_vao, background_vao};
        glDeleteVertexArrays(3, arrays);
        glDeleteTextures(1, &skin_texture);
        glDeleteTextures(2, wrinkle_textures);
    }
};

FaceRenderer::FaceRenderer(const face::FaceModel& model)
    : model_(model), gl_(std::make_unique<Gl>()) {
    auto& g = *gl_;
    g.face_program = link(kFaceVertex, kFaceFragment, "face");
    g.line_program = link(kLineVertex, kLineFragment, "overlay");
    g.background_program = link(kBackgroundVertex, kBackgroundFragment, "background");
    g.shadow_program = link(kShadowVertex, kShadowFragment, "shadow");
    const auto& mesh = model.mesh;
    glGenVertexArrays(1, &g.face_vao);
    glBindVertexArray(g.face_vao);
    auto attribute = [](GLuint& vbo, GLuint location, int components, const void* data,
                        std::size_t bytes, GLenum usage) {
        glGenBuffers(1, &vbo);
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, usage);
        glEnableVertexAttribArray(location);
        glVertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, 0, nullptr);
    };
    std::size_t n = mesh.vertexCount();
    std::vector<float> no_heat(n, 0.0f);
    attribute(g.position_vbo, 0, 3, mesh.positions.data(), n * sizeof(glm::vec3), GL_DYNAMIC_DRAW);
    attribute(g.normal_vbo, 1, 3, nullptr, n * sizeof(glm::vec3), GL_DYNAMIC_DRAW);
    attribute(g.colour_vbo, 2, 3, mesh.colours.data(), n * sizeof(glm::vec3), GL_STATIC_DRAW);
    // An untextured vertex takes the coordinates of the nearest textured one, so a triangle joining
    // the two samples the skin near its edge rather than sweeping across the whole texture.
    std::vector<glm::vec2> uvs = mesh.uvs;
    std::vector<float> textured(n, 0.0f);
    std::vector<std::size_t> textured_ids;
    for (std::size_t v = 0; v < n; ++v) {
        if (mesh.uvs[v].x >= 0.0f) {
            textured[v] = 1.0f;
            textured_ids.push_back(v);
        }
    }
    // The eyeballs the rig turns are marked -1 so the shader shades them as eyes, the inside of
    // the mouth -2 minus the share of light that reaches it (both untextured).
    std::vector<float> material = textured;
    const auto markPart = [&](const std::string& name, float code) {
        const auto part = mesh.partIndex(name);
        if (!part) return;
        for (std::size_t v = 0; v < n; ++v)
            if (mesh.vertex_part[v] == *part && textured[v] == 0.0f) material[v] = code;
    };
    for (const auto& eye : model.rig.eyeMotion().eyes) markPart(eye.part, -1.0f);
    for (const char* inside : kInteriorParts) {
        const auto part = mesh.partIndex(inside);
        if (!part) continue;
        float brightest = 0.0f;
        for (std::size_t v = 0; v < n; ++v) {
            if (mesh.vertex_part[v] == *part)
                brightest =
                    std::max({brightest, mesh.colours[v].r, mesh.colours[v].g, mesh.colours[v].b});
        }
        for (std::size_t v = 0; v < n; ++v) {
            if (mesh.vertex_part[v] != *part || textured[v] != 0.0f) continue;
            const glm::vec3& c = mesh.colours[v];
            const float share = brightest > 0.0f ? std::max({c.r, c.g, c.b}) / brightest : 1.0f;
            material[v] = -2.0f - share;
        }
    }
    for (std::size_t v = 0; v < n && !textured_ids.empty(); ++v) {
        if (textured[v] > 0.0f) continue;
        std::size_t nearest = textured_ids.front();
        float best = std::numeric_limits<float>::infinity();
        for (std::size_t t : textured_ids) {
            const float d = glm::distance(mesh.positions[v], mesh.positions[t]);
            if (d < best) {
                best = d;
                nearest = t;
            }
        }
        uvs[v] = mesh.uvs[nearest];
    }
    attribute(g.uv_vbo, 3, 2, uvs.data(), n * sizeof(glm::vec2), GL_STATIC_DRAW);
    attribute(g.material_vbo, 5, 1, material.data(), n * sizeof(float), GL_STATIC_DRAW);
    attribute(g.heat_vbo, 4, 1, no_heat.data(), n * sizeof(float), GL_DYNAMIC_DRAW);
    // Ambient occlusion of the skin, lips, head and hair, worked out on the rest shape the first
    // time a draw asks for it (see ensureOcclusion) and carried with the vertices. The eyeballs
    // turn in their sockets, and the inside of the mouth, the teeth and the sockets' linings are
    // hidden at rest, so a rest value would not follow them: they keep their own shading.
    for (std::size_t v = 0; v < n; ++v) {
        const bool teeth = mesh.parts[mesh.vertex_part[v]].name.starts_with("teeth");
        if (material[v] >= 0.0f && !teeth)
            occlusion_receivers_.push_back(static_cast<std::uint32_t>(v));
    }
    const std::vector<float> all_open(n, 1.0f);
    attribute(g.open_vbo, 6, 1, all_open.data(), n * sizeof(float), GL_STATIC_DRAW);
    glGenBuffers(1, &g.ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.triangles.size() * sizeof(glm::uvec3)),
                 mesh.triangles.data(), GL_STATIC_DRAW);
    g.index_count = static_cast<GLsizei>(mesh.triangles.size() * 3);

    glGenVertexArrays(1, &g.line_vao);
    glBindVertexArray(g.line_vao);
    glGenBuffers(1, &g.line_vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.line_vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(LineVertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(LineVertex),
                          reinterpret_cast<void*>(offsetof(LineVertex, colour)));
    glGenVertexArrays(1, &g.background_vao);
    glBindVertexArray(0);

    // A neutral grey when the face has no texture, so a missing optional file is not fatal.
    Image skin{1, 1, {200, 170, 150, 255}};
    if (!model.texture_path.empty()) skin = readPng(model.texture_path);
    glGenTextures(1, &g.skin_texture);
    glBindTexture(GL_TEXTURE_2D, g.skin_texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, skin.width, skin.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 skin.rgba.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

    // Wrinkle height maps: linear data, not colour; mipmapped so distant creases fade, not alias.
    for (const auto& path : model.wrinkle_paths) {
        Image map = readPng(path);
        GLuint& texture = g.wrinkle_textures[g.wrinkle_count++];
        glGenTextures(1, &texture);
        glBindTexture(GL_TEXTURE_2D, texture);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, map.width, map.height, 0, GL_RGBA,
                     GL_UNSIGNED_BYTE, map.rgba.data());
        glGenerateMipmap(GL_TEXTURE_2D);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        if (g.wrinkle_count == 2) break;
    }
    wrinkle_weights_.assign(2 * model.rig.wrinkles().layers.size(), 0.0f);
    const auto& eyes = model.influence.headMotion().eyes;
    for (std::size_t e = 0; e < eyes.size(); ++e) {
        if (eyes[e].upper_margin.empty()) continue;
        const auto margin = static_cast<std::size_t>(eyes[e].upper_margin.front());
        if (margin < mesh.uvs.size()) lash_eyes_.emplace_back(e, mesh.uvs[margin].x > 0.5f ? 1 : 0);
    }

    std::vector<glm::vec3> rest_normals(n);
    face::computeNormals(mesh.positions, mesh.triangles, rest_normals);
    setPose(mesh.positions, rest_normals);
}

void FaceRenderer::ensureOcclusion() {
    if (occlusion_ready_) return;
    const auto& mesh = model_.mesh;
    std::vector<glm::vec3> rest_normals(mesh.vertexCount());
    face::computeNormals(mesh.positions, mesh.triangles, rest_normals);
    const std::vector<float> open =
        face::ambientOcclusion(mesh.positions, rest_normals, mesh.triangles, occlusion_receivers_);
    glBindBuffer(GL_ARRAY_BUFFER, gl_->open_vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(open.size() * sizeof(float)),
                    open.data());
    occlusion_ready_ = true;
}

FaceRenderer::~FaceRenderer() = default;

FaceRenderer::ShadowFrame FaceRenderer::drawShadowMap(const glm::mat4& view) {
    auto& g = *gl_;
    // The caller's target and viewport, bound again once the map is drawn.
    GLint previous_framebuffer = 0;
    GLint previous_viewport[4] = {};
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous_framebuffer);
    glGetIntegerv(GL_VIEWPORT, previous_viewport);
    if (g.shadow_fbo == 0) {
        glGenTextures(1, &g.shadow_texture);
        glBindTexture(GL_TEXTURE_2D, g.shadow_texture);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, kShadowMapSize, kShadowMapSize, 0,
                     GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, nullptr);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
        const float unshadowed[4] = {1.0f, 1.0f, 1.0f, 1.0f};
        glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, unshadowed);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
        glGenFramebuffers(1, &g.shadow_fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, g.shadow_fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, g.shadow_texture,
                               0);
        glDrawBuffer(GL_NONE);
        glReadBuffer(GL_NONE);
    }
    // The light looks at the posed head from the key's side; an orthographic box round the
    // head's bounding sphere holds all of it whatever the pose.
    const glm::mat3 view_to_world = glm::transpose(glm::mat3(view));
    const glm::vec3 towards_light = glm::normalize(view_to_world * kKeyDirection);
    const glm::vec3 up = view_to_world * glm::vec3(0.0f, 1.0f, 0.0f);
    const float radius = std::max(pose_radius_, 1.0f);
    const glm::mat4 light_view =
        glm::lookAt(pose_centre_ + towards_light * (2.0f * radius), pose_centre_, up);
    const glm::mat4 light_clip =
        glm::ortho(-radius, radius, -radius, radius, radius, 3.0f * radius) * light_view;

    glBindFramebuffer(GL_FRAMEBUFFER, g.shadow_fbo);
    glViewport(0, 0, kShadowMapSize, kShadowMapSize);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClear(GL_DEPTH_BUFFER_BIT);
    // Both sides of every part cast: the lips' and lids' edges are open surfaces, and a back
    // face nearer the light hides what lies behind it as well as a front face does.
    glDisable(GL_CULL_FACE);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(2.0f, 4.0f);
    glUseProgram(g.shadow_program);
    glUniformMatrix4fv(glGetUniformLocation(g.shadow_program, "u_light"), 1, GL_FALSE,
                       glm::value_ptr(light_clip));
    glBindVertexArray(g.face_vao);
    glDrawElements(GL_TRIANGLES, g.index_count, GL_UNSIGNED_INT, nullptr);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous_framebuffer));
    glViewport(previous_viewport[0], previous_viewport[1], previous_viewport[2],
               previous_viewport[3]);
    // Clip space to the map's texture coordinates and depth (0..1).
    const glm::mat4 to_texture = glm::translate(glm::mat4(1.0f), glm::vec3(0.5f)) *
                                 glm::scale(glm::mat4(1.0f), glm::vec3(0.5f));
    return {to_texture * light_clip, 5.0f * 2.0f * radius / kShadowMapSize,
            kShadowPenumbraCm / (2.0f * radius)};
}

void FaceRenderer::setPose(std::span<const glm::vec3> positions, std::span<const glm::vec3> normals,
                           std::span<const float> activations) {
    if (positions.size() != model_.mesh.vertexCount() || normals.size() != positions.size()) {
        throw std::invalid_argument("face renderer: the pose does not match the mesh");
    }
    if (activations.empty()) {
        std::fill(wrinkle_weights_.begin(), wrinkle_weights_.end(), 0.0f);
    } else {
        wrinkle_weights_ = model_.rig.wrinkleWeights(activations);
    }
    positions_.assign(positions.begin(), positions.end());
    // The lashes of a shut eye show as its upper lid comes down to the lower: none while the lids
    // are half open or more, all once the gap is a fifth of its rest width (a slit, a squint, a
    // blink's closed frames).
    shut_lashes_[0] = shut_lashes_[1] = 0.0f;
    for (const auto& [eye, half] : lash_eyes_) {
        const float closure = face::lidClosure(model_.influence.headMotion().eyes[eye], positions);
        shut_lashes_[half] = glm::smoothstep(0.5f, 0.8f, closure);
    }
    glm::vec3 low(std::numeric_limits<float>::max()), high(-std::numeric_limits<float>::max());
    for (const glm::vec3& p : positions) {
        low = glm::min(low, p);
        high = glm::max(high, p);
    }
    pose_centre_ = 0.5f * (low + high);
    pose_radius_ = 0.5f * glm::length(high - low);
    glBindBuffer(GL_ARRAY_BUFFER, gl_->position_vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(positions.size_bytes()),
                    positions.data());
    glBindBuffer(GL_ARRAY_BUFFER, gl_->normal_vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(normals.size_bytes()),
                    normals.data());
}

std::vector<float> FaceRenderer::influenceMagnitudes(const face::FaceModel& model, int channel) {
    std::vector<float> heat(model.mesh.vertexCount(), 0.0f);
    if (channel < 0 || static_cast<std::size_t>(channel) >= model.rig.channelCount()) return heat;
    const auto& c = model.rig.channel(static_cast<std::size_t>(channel));
    if (c.kind == face::ChannelKind::Jaw) {
        heat = model.influence.jawWeights();
        return heat;
    }
    const face::HeadMotionWeights& motion = model.influence.headMotion();
    if (c.kind == face::ChannelKind::Head && !motion.head.empty()) {
        // How much of a head turn each vertex takes: both joints' shares.
        const float neck_share = model.rig.headMotion().neck_share;
        for (std::size_t v = 0; v < heat.size(); ++v)
            heat[v] = (1.0f - neck_share) * motion.head[v] + neck_share * motion.neck[v];
        return heat;
    }
    if (c.kind == face::ChannelKind::Eyes) {
        for (const face::EyeWeights& eye : motion.eyes) {
            for (std::uint32_t v : eye.eyeball) heat[v] = 1.0f;
            for (const auto& lid : eye.lids) heat[lid.vertex] = std::max(lid.upper, lid.lower);
        }
        return heat;
    }
    float largest = 0.0f;
    for (const auto& vi : model.influence.channel(static_cast<std::size_t>(channel))) {
        float m = glm::length(std::min(vi.gain, vi.limit) * vi.toward + vi.push);
        heat[vi.vertex] = m;
        largest = std::max(largest, m);
    }
    if (largest > 0.0f) {
        for (auto& h : heat) h /= largest;
    }
    return heat;
}

void FaceRenderer::draw(const OrbitCamera& camera, const RenderOptions& options, int width,
                        int height) {
    auto& g = *gl_;
    int heat_channel = options.heat_map ? options.selected_channel : -1;
    if (heat_channel != heat_channel_) {
        auto heat = influenceMagnitudes(model_, heat_channel);
        glBindBuffer(GL_ARRAY_BUFFER, g.heat_vbo);
        glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(heat.size() * sizeof(float)),
                        heat.data());
        heat_channel_ = heat_channel;
    }
    glm::mat4 view = camera.view();
    glm::mat4 projection =
        camera.projection(static_cast<float>(width) / static_cast<float>(std::max(height, 1)));
    const ShadowFrame shadow = options.key_shadows ? drawShadowMap(view) : ShadowFrame{};

    glDisable(GL_DEPTH_TEST);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(g.background_program);
    glUniform3fv(glGetUniformLocation(g.background_program, "u_top"), 1,
                 glm::value_ptr(options.background_top));
    glUniform3fv(glGetUniformLocation(g.background_program, "u_bottom"), 1,
                 glm::value_ptr(options.background_bottom));
    glBindVertexArray(g.background_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(g.face_program);
    glUniformMatrix4fv(glGetUniformLocation(g.face_program, "u_view"), 1, GL_FALSE,
                       glm::value_ptr(view));
    glUniformMatrix4fv(glGetUniformLocation(g.face_program, "u_projection"), 1, GL_FALSE,
                       glm::value_ptr(projection));
    glUniform1i(glGetUniformLocation(g.face_program, "u_heat_map"), heat_channel >= 0 ? 1 : 0);
    glUniform1i(glGetUniformLocation(g.face_program, "u_flat_colour"), 0);
    glUniform3fv(glGetUniformLocation(g.face_program, "u_key_dir"), 1,
                 glm::value_ptr(kKeyDirection));
    glUniform1i(glGetUniformLocation(g.face_program, "u_shadows"), options.key_shadows ? 1 : 0);
    glUniformMatrix4fv(glGetUniformLocation(g.face_program, "u_light"), 1, GL_FALSE,
                       glm::value_ptr(shadow.world_to_map));
    glUniform1f(glGetUniformLocation(g.face_program, "u_normal_offset"), shadow.normal_offset_cm);
    glUniform1f(glGetUniformLocation(g.face_program, "u_shadow_softness"), shadow.softness);
    glUniform1i(glGetUniformLocation(g.face_program, "u_shadow_map"), 3);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, options.key_shadows ? g.shadow_texture : 0);
    glActiveTexture(GL_TEXTURE0);
    if (options.ambient_occlusion) ensureOcclusion();
    glUniform1i(glGetUniformLocation(g.face_program, "u_occlusion"),
                options.ambient_occlusion ? 1 : 0);
    glUniform1i(glGetUniformLocation(g.face_program, "u_skin"), 0);
    glUniform2f(glGetUniformLocation(g.face_program, "u_shut_lashes"), shut_lashes_[0],
                shut_lashes_[1]);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, g.skin_texture);
    // Layer i is component i % 4 of texture i / 4 (the rig names both; the shipped rig keeps
    // them in that order, and other orders are placed where they point).
    float left[8] = {}, right[8] = {};
    const auto& layers = model_.rig.wrinkles().layers;
    for (std::size_t i = 0; i < layers.size(); ++i) {
        const int slot = layers[i].texture * 4 + layers[i].component;
        left[slot] += wrinkle_weights_[2 * i];
        right[slot] += wrinkle_weights_[2 * i + 1];
    }
    const GLint samplers[2] = {1, 2};
    glUniform1iv(glGetUniformLocation(g.face_program, "u_wrinkles"), 2, samplers);
    glUniform4fv(glGetUniformLocation(g.face_program, "u_wrinkle_left"), 2, left);
    glUniform4fv(glGetUniformLocation(g.face_program, "u_wrinkle_right"), 2, right);
    glUniform1f(glGetUniformLocation(g.face_program, "u_wrinkle_depth"),
                model_.rig.wrinkles().depth);
    GLint active[2] = {0, 0};
    for (int slot = 0; slot < 8; ++slot) {
        if ((left[slot] > 0.0f || right[slot] > 0.0f) && slot / 4 < g.wrinkle_count)
            active[slot / 4] = 1;
    }
    glUniform1iv(glGetUniformLocation(g.face_program, "u_wrinkle_active"), 2, active);
    for (int t = 0; t < 2; ++t) {
        glActiveTexture(GL_TEXTURE1 + t);
        glBindTexture(GL_TEXTURE_2D, g.wrinkle_textures[t]);
    }
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(g.face_vao);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    // Every part is a surface seen from one side (the skull, the eyeballs, the teeth, the inside of
    // the mouth), so back faces are culled: on a software rasteriser half the head's triangles
    // would otherwise be shaded and then hidden.
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glDrawElements(GL_TRIANGLES, g.index_count, GL_UNSIGNED_INT, nullptr);
    glDisable(GL_CULL_FACE);
    glDisable(GL_POLYGON_OFFSET_FILL);
    if (options.wireframe) {
        glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
        glUniform1i(glGetUniformLocation(g.face_program, "u_flat_colour"), 1);
        glUniform3f(glGetUniformLocation(g.face_program, "u_colour"), 0.15f, 0.12f, 0.11f);
        glDrawElements(GL_TRIANGLES, g.index_count, GL_UNSIGNED_INT, nullptr);
        glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    }
    if (options.muscle_overlay) {
        auto lines = overlayLines(model_.rig, options.selected_channel);
        glDisable(GL_DEPTH_TEST);
        glUseProgram(g.line_program);
        glUniformMatrix4fv(glGetUniformLocation(g.line_program, "u_view"), 1, GL_FALSE,
                           glm::value_ptr(view));
        glUniformMatrix4fv(glGetUniformLocation(g.line_program, "u_projection"), 1, GL_FALSE,
                           glm::value_ptr(projection));
        glBindVertexArray(g.line_vao);
        glBindBuffer(GL_ARRAY_BUFFER, g.line_vbo);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(lines.size() * sizeof(LineVertex)),
                     lines.data(), GL_STREAM_DRAW);
        glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(lines.size()));
    }
    glBindVertexArray(0);
    glUseProgram(0);
}

}  // namespace facsimile::render
