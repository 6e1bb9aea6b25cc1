// OBJ scenes as planar patches. tinyobjloader reads the face structure; a line index of our own gives
// every error its line and checks the numbers that tinyobjloader would silently read as 0.
#include "solver/scene/scene.h"

#include "solver/math/geometry.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string_view>

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include "solver/errors.h"

namespace penumbra {

namespace {

// Polygons whose area is below this fraction of their own extent squared have no area.
constexpr double kMinRelativeArea = 1e-12;
// A quad stays whole when every corner lies this close to its plane, relative to its diagonal.
constexpr double kPlanarRelativeDistance = 1e-6;
// Coordinates beyond this would overflow the squared and fourth-power distances of form factors.
constexpr double kMaxCoordinate = 1e18;

std::string located(const std::string& file, int line, const std::string& message) {
  if (file.empty()) return line > 0 ? fmt::format("line {}: {}", line, message) : message;
  return line > 0 ? fmt::format("{}:{}: {}", file, line, message) : fmt::format("{}: {}", file, message);
}

bool is_finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

double max_abs_component(const Vec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

// Length scaled first, so that tiny or huge components neither underflow nor overflow when squared.
double robust_length(const Vec3& v) {
  if (!is_finite(v)) return std::numeric_limits<double>::infinity();
  const double scale = max_abs_component(v);
  return scale > 0 ? scale * glm::length(v / scale) : 0.0;
}

Vec3 robust_normalize(const Vec3& v) {
  const Vec3 scaled = v / max_abs_component(v);
  return scaled / glm::length(scaled);
}

double cross2(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Ear clipping of a polygon given counter-clockwise in 2D; returns corner index triples. Among the
// valid ears it clips the one with the shortest diagonal (in 3D), which gives well-shaped triangles
// and splits a non-planar quad along its shorter diagonal. Clipping an ear changes only its two
// neighbours, so each step re-examines those two: O(n^2) in all.
std::vector<std::array<int, 3>> clip_ears(const std::vector<Vec2>& flat, const std::vector<Vec3>& space,
                                          double min_doubled_area) {
  const int n = static_cast<int>(flat.size());
  constexpr double kNotAnEar = std::numeric_limits<double>::infinity();
  std::vector<int> previous(n), next(n);
  for (int i = 0; i < n; ++i) {
    previous[i] = (i + n - 1) % n;
    next[i] = (i + 1) % n;
  }
  const auto turn_at = [&](int b) { return cross2(flat[previous[b]], flat[b], flat[next[b]]); };
  // The length of the diagonal an ear at b would cut, or kNotAnEar.
  const auto ear_diagonal = [&](int b) {
    const int a = previous[b], c = next[b];
    if (turn_at(b) <= min_doubled_area) return kNotAnEar;
    for (int m = next[c]; m != a; m = next[m]) {
      const Vec2& p = flat[m];
      if (p == flat[a] || p == flat[b] || p == flat[c]) continue;
      if (cross2(flat[a], flat[b], p) >= 0 && cross2(flat[b], flat[c], p) >= 0 &&
          cross2(flat[c], flat[a], p) >= 0) {
        return kNotAnEar;
      }
    }
    return glm::length(space[c] - space[a]);
  };
  std::vector<double> diagonal(n);
  for (int b = 0; b < n; ++b) diagonal[b] = ear_diagonal(b);

  std::vector<std::array<int, 3>> triangles;
  int start = 0;
  for (int remaining = n; remaining > 3; --remaining) {
    int clipped = start;
    for (int b = next[start]; b != start; b = next[b]) {
      if (diagonal[b] < diagonal[clipped]) clipped = b;
    }
    // No ear means a degenerate or self-intersecting remainder: clip its most convex corner anyway.
    if (diagonal[clipped] == kNotAnEar) {
      for (int b = next[start]; b != start; b = next[b]) {
        if (turn_at(b) > turn_at(clipped)) clipped = b;
      }
    }
    const int a = previous[clipped], c = next[clipped];
    triangles.push_back({a, clipped, c});
    next[a] = c;
    previous[c] = a;
    start = a;
    diagonal[a] = ear_diagonal(a);
    diagonal[c] = ear_diagonal(c);
  }
  triangles.push_back({previous[start], start, next[start]});
  return triangles;
}

}  // namespace

Vec3 Patch::centroid() const {
  const Vec3 mean_of_three = (corners[0] + corners[1] + corners[2]) / 3.0;
  if (corner_count == 3) return mean_of_three;
  // A quad's centroid is the area-weighted mean of its two triangles' centroids.
  const double area_012 = robust_length(glm::cross(corners[1] - corners[0], corners[2] - corners[0]));
  const double area_023 = robust_length(glm::cross(corners[2] - corners[0], corners[3] - corners[0]));
  const Vec3 mean_023 = (corners[0] + corners[2] + corners[3]) / 3.0;
  const double total = area_012 + area_023;
  if (!(total > 0)) return (corners[0] + corners[1] + corners[2] + corners[3]) / 4.0;
  return (mean_of_three * area_012 + mean_023 * area_023) / total;
}

bool Scene::has_emitter() const {
  return std::any_of(patches.begin(), patches.end(),
                     [&](const Patch& p) { return p.area > 0 && material_of(p).is_emitter(); });
}

int Scene::add_material(Material m) {
  materials.push_back(std::move(m));
  return static_cast<int>(materials.size()) - 1;
}

int Scene::add_object(std::string name) {
  objects.push_back(Object{std::move(name)});
  return static_cast<int>(objects.size()) - 1;
}

void Scene::update_bounds() {
  if (patches.empty()) {
    bounds_min = bounds_max = Vec3(0.0);
    return;
  }
  bounds_min = bounds_max = patches.front().corners[0];
  for (const Patch& p : patches) {
    for (int i = 0; i < p.corner_count; ++i) {
      bounds_min = glm::min(bounds_min, p.corners[i]);
      bounds_max = glm::max(bounds_max, p.corners[i]);
    }
  }
}

void Scene::add_polygon(const std::vector<Vec3>& corners, int material, int object, int line,
                        const std::vector<int>& vertex_ids, const std::vector<Vec2>& uvs) {
  const auto drop = [&](const std::string& why) {
    warnings.push_back(
        located(path, line, fmt::format("polygon with {} corners dropped: {}", corners.size(), why)));
  };
  if (!std::all_of(corners.begin(), corners.end(), is_finite)) return drop("a corner is not finite");

  // Consecutive repeats of a corner (including last = first) add nothing to the outline.
  std::vector<int> kept;
  for (int i = 0; i < static_cast<int>(corners.size()); ++i) {
    if (kept.empty() || corners[i] != corners[kept.back()]) kept.push_back(i);
  }
  while (kept.size() > 1 && corners[kept.front()] == corners[kept.back()]) kept.pop_back();
  if (kept.size() < 3) return drop("fewer than 3 distinct corners");

  std::vector<Vec3> outline;
  for (int i : kept) outline.push_back(corners[i]);
  Vec3 lo = outline[0], hi = outline[0];
  for (const Vec3& p : outline) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const double extent = robust_length(hi - lo);
  const double min_area = kMinRelativeArea * extent * extent;
  const Vec3 newell = doubled_vector_area(outline);
  const double area = robust_length(newell) / 2;
  if (!std::isfinite(area) || !std::isfinite(extent)) return drop("its coordinates are too large");
  if (!(area > min_area)) return drop("zero area");
  const Vec3 normal = robust_normalize(newell);

  const bool has_uv = !uvs.empty() && uvs.size() == corners.size();
  const auto emit = [&](const std::vector<int>& local) {
    std::vector<Vec3> piece;
    for (int i : local) piece.push_back(outline[i]);
    const Vec3 piece_newell = doubled_vector_area(piece);
    const double piece_area = robust_length(piece_newell) / 2;
    if (!(piece_area > min_area)) return;
    Patch patch;
    patch.corner_count = static_cast<int>(local.size());
    for (std::size_t j = 0; j < local.size(); ++j) {
      const int source = kept[local[j]];
      patch.corners[j] = corners[source];
      patch.vertex_ids[j] = source < static_cast<int>(vertex_ids.size()) ? vertex_ids[source] : -1;
      if (has_uv) patch.uv[j] = uvs[source];
    }
    patch.has_uv = has_uv;
    patch.normal = robust_normalize(piece_newell);
    patch.area = piece_area;
    patch.material = material;
    patch.object = object;
    patch.line = line;
    patches.push_back(patch);
  };

  const int n = static_cast<int>(outline.size());
  if (n == 3) return emit({0, 1, 2});
  if (n == 4) {
    const double diagonal =
        std::max(glm::length(outline[2] - outline[0]), glm::length(outline[3] - outline[1]));
    const Vec3 center = (outline[0] + outline[1] + outline[2] + outline[3]) / 4.0;
    bool planar_and_convex = true;
    for (int i = 0; i < 4; ++i) {
      const Vec3 turn = glm::cross(outline[i] - outline[(i + 3) % 4], outline[(i + 1) % 4] - outline[i]);
      planar_and_convex =
          planar_and_convex &&
          std::abs(glm::dot(outline[i] - center, normal)) <= kPlanarRelativeDistance * diagonal &&
          glm::dot(turn, normal) > min_area;
    }
    if (planar_and_convex) return emit({0, 1, 2, 3});
  }

  // Triangulate in the polygon's plane, in a basis (u, v) with u x v = normal so the outline runs
  // counter-clockwise in 2D.
  const Vec3 axis = std::abs(normal.x) <= std::abs(normal.y) && std::abs(normal.x) <= std::abs(normal.z)
                        ? Vec3(1, 0, 0)
                        : (std::abs(normal.y) <= std::abs(normal.z) ? Vec3(0, 1, 0) : Vec3(0, 0, 1));
  const Vec3 u = glm::normalize(glm::cross(normal, axis));
  const Vec3 v = glm::cross(normal, u);
  std::vector<Vec2> flat;
  for (const Vec3& p : outline) flat.emplace_back(glm::dot(p - lo, u), glm::dot(p - lo, v));
  bool faces_backwards = false;
  for (const auto& triangle : clip_ears(flat, outline, 2 * min_area)) {
    emit({triangle[0], triangle[1], triangle[2]});
    const Vec3 winding =
        glm::cross(outline[triangle[1]] - outline[triangle[0]], outline[triangle[2]] - outline[triangle[0]]);
    faces_backwards = faces_backwards || glm::dot(winding, normal) < -2 * min_area;
  }
  if (faces_backwards) {
    warnings.push_back(
        located(path, line, "self-intersecting polygon: some of its triangles face backwards"));
  }
}

namespace {

// One `f` line: where its text is, for messages, and what applies to it.
struct FaceLine {
  int line = 0;
  std::size_t text_begin = 0, text_size = 0;
  int object = 0;   // Scene object index
  int usemtl = -1;  // index into ObjIndex::usemtl, -1 before any `usemtl`
};

struct NamedLine {
  std::string name;
  int line = 0;
};

// What the OBJ text says, line by line, beyond what tinyobjloader reports.
struct ObjIndex {
  std::vector<FaceLine> faces;
  std::vector<NamedLine> usemtl;
  std::vector<NamedLine> mtllib;  // one entry per file named
};

// A material as its MTL file writes it, for lines in messages and exact (double) values.
struct MtlEntry {
  std::string file;
  int line = 0;
  std::string name;
  Rgb kd{0.0}, ke{0.0};  // tinyobjloader's defaults when the line is absent
};

// Splits text into lines the way tinyobjloader does: "\n", "\r\n" and a lone "\r" all end a line.
template <typename Visit>
void for_each_line(const std::string& text, Visit visit) {
  std::size_t begin = 0;
  int number = 0;
  while (begin < text.size()) {
    const std::size_t end = std::min(text.find_first_of("\r\n", begin), text.size());
    visit(++number, begin, std::string_view(text).substr(begin, end - begin));
    const bool crlf = end + 1 < text.size() && text[end] == '\r' && text[end + 1] == '\n';
    begin = end + (crlf ? 2 : 1);
  }
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (true) {
    i = line.find_first_not_of(" \t", i);
    if (i == std::string_view::npos) break;
    const std::size_t end = std::min(line.find_first_of(" \t", i), line.size());
    words.push_back(line.substr(i, end - i));
    i = end;
  }
  return words;
}

std::string join(const std::vector<std::string_view>& words, std::size_t first) {
  std::string joined;
  for (std::size_t i = first; i < words.size(); ++i) {
    if (!joined.empty()) joined += ' ';
    joined += words[i];
  }
  return joined;
}

// Reads a whole word as a finite number; otherwise says what is wrong with it.
double parse_number(std::string_view word, const std::string& what, const std::string& file, int line) {
  std::string_view digits = word;
  if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
  double value = 0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (end != digits.data() + digits.size() || digits.empty() ||
      (error != std::errc() && error != std::errc::result_out_of_range)) {
    throw InputError(file, line, fmt::format("{} '{}' is not a number", what, word));
  }
  if (error == std::errc::result_out_of_range || !std::isfinite(value)) {
    throw InputError(file, line, fmt::format("{} '{}' is not a finite number", what, word));
  }
  if (std::abs(value) > kMaxCoordinate) {
    throw InputError(file, line, fmt::format("{} '{}' exceeds {} in magnitude", what, word, kMaxCoordinate));
  }
  return value;
}

// The numbers after a keyword, up to a trailing comment.
std::vector<double> parse_numbers(const std::vector<std::string_view>& words, const std::string& what,
                                  const std::string& file, int line) {
  std::vector<double> numbers;
  for (std::size_t i = 1; i < words.size() && words[i][0] != '#'; ++i) {
    numbers.push_back(parse_number(words[i], what, file, line));
  }
  return numbers;
}

std::string read_file(const std::filesystem::path& path, const std::string& name, int line_for_errors) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw InputError(name, line_for_errors,
                     std::filesystem::exists(path, error) ? "not a regular file" : "no such file");
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw InputError(name, line_for_errors, "cannot open the file");
  std::ostringstream text;
  text << stream.rdbuf();
  if (stream.bad()) throw InputError(name, line_for_errors, "cannot read the file");
  return text.str();
}

// Where load_obj looks for a library an OBJ's `mtllib` names: beside the OBJ.
std::filesystem::path library_path(const std::filesystem::path& obj, const std::string& name) {
  return obj.parent_path() / name;
}

// Indexes the OBJ text, checks its numbers and fills scene.positions and scene.objects.
ObjIndex index_obj(const std::string& text, const std::string& stem, Scene& scene) {
  ObjIndex index;
  std::string object_name, group_name;
  std::map<std::string, int> object_of_name;
  int current_object = -1;
  int current_usemtl = -1;
  for_each_line(text, [&](int line, std::size_t begin, std::string_view content) {
    const std::vector<std::string_view> words = split_words(content);
    if (words.empty() || words[0][0] == '#') return;
    const std::string_view keyword = words[0];
    if (keyword == "v") {
      const std::vector<double> xyz = parse_numbers(words, "vertex coordinate", scene.path, line);
      if (xyz.size() < 3) {
        throw InputError(scene.path, line, fmt::format("a vertex needs 3 coordinates, found {}", xyz.size()));
      }
      scene.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
    } else if (keyword == "vt") {
      const std::vector<double> uvw = parse_numbers(words, "texture coordinate", scene.path, line);
      if (uvw.empty()) throw InputError(scene.path, line, "a texture coordinate needs at least 1 number");
    } else if (keyword == "f") {
      const int corner_count = static_cast<int>(words.size()) - 1;
      if (corner_count < 3) {
        throw InputError(scene.path, line,
                         fmt::format("a face needs at least 3 vertices, found {}", corner_count));
      }
      if (current_object < 0) {
        const std::string name = !object_name.empty() ? object_name : !group_name.empty() ? group_name : stem;
        const auto found = object_of_name.find(name);
        current_object = found != object_of_name.end() ? found->second : scene.add_object(name);
        object_of_name.emplace(name, current_object);
      }
      index.faces.push_back({line, begin, content.size(), current_object, current_usemtl});
    } else if (keyword == "o") {
      object_name = join(words, 1);
      current_object = -1;
    } else if (keyword == "g") {
      group_name = join(words, 1);
      current_object = -1;
    } else if (keyword == "usemtl") {
      index.usemtl.push_back({words.size() > 1 ? std::string(words[1]) : std::string(), line});
      current_usemtl = static_cast<int>(index.usemtl.size()) - 1;
    } else if (keyword == "mtllib") {
      for (std::size_t i = 1; i < words.size(); ++i) index.mtllib.push_back({std::string(words[i]), line});
    }
  });
  return index;
}

// Indexes one MTL file: the `newmtl` line of each material and its Kd and Ke, read in double. Every
// other parameter (Ks, Ns, d, illum, map_Kd, ...) is named in one warning, with the line of its first use.
void index_mtl(const std::string& text, const std::string& file, std::vector<MtlEntry>& entries,
               std::vector<std::string>& warnings) {
  std::size_t current = entries.size();  // none until the first `newmtl` of this file
  std::vector<NamedLine> ignored;        // in order of first use
  for_each_line(text, [&](int line, std::size_t, std::string_view content) {
    const std::vector<std::string_view> words = split_words(content);
    if (words.empty() || words[0][0] == '#') return;
    if (words[0] != "newmtl" && words[0] != "Kd" && words[0] != "Ke" &&
        std::none_of(ignored.begin(), ignored.end(), [&](const NamedLine& seen) { return seen.name == words[0]; }))
      ignored.push_back({std::string(words[0]), line});
    if (words[0] == "newmtl") {
      // tinyobjloader names the material by the rest of the line, trailing blanks trimmed.
      const std::size_t start = content.find("newmtl") + 7;
      std::string name(start < content.size() ? content.substr(start) : std::string_view());
      name.erase(name.find_last_not_of(" \t") + 1);
      current = entries.size();
      entries.push_back({file, line, name, Rgb(0.0), Rgb(0.0)});
    } else if ((words[0] == "Kd" || words[0] == "Ke") && current < entries.size()) {
      const std::vector<double> values = parse_numbers(words, std::string(words[0]), file, line);
      if (values.size() != 1 && values.size() != 3) {
        throw InputError(file, line,
                         fmt::format("{} needs 1 or 3 numbers, found {}", words[0], values.size()));
      }
      // "Kd r" alone means grey, as the MTL format defines.
      const Rgb colour = values.size() == 1 ? Rgb(values[0]) : Rgb(values[0], values[1], values[2]);
      (words[0] == "Kd" ? entries[current].kd : entries[current].ke) = colour;
    }
  });
  if (ignored.empty()) return;
  std::string names;
  for (const NamedLine& key : ignored) names += fmt::format("{}{} (line {})", names.empty() ? "" : ", ", key.name, key.line);
  warnings.push_back(located(file, ignored.front().line,
                             "ignored (Penumbra simulates diffuse reflection Kd and emission Ke only): " + names));
}

void check_material(const MtlEntry& entry) {
  for (int c = 0; c < 3; ++c) {
    if (entry.kd[c] >= 1) {
      throw InputError(
          entry.file, entry.line,
          fmt::format("material '{}': Kd {} must be in [0, 1): a reflectance of 1 or more creates energy",
                      entry.name, entry.kd[c]));
    }
    if (entry.kd[c] < 0) {
      throw InputError(
          entry.file, entry.line,
          fmt::format("material '{}': Kd {} must be in [0, 1): a negative reflectance is not physical",
                      entry.name, entry.kd[c]));
    }
    if (entry.ke[c] < 0) {
      throw InputError(
          entry.file, entry.line,
          fmt::format("material '{}': Ke {} must not be negative: a negative emission is not physical",
                      entry.name, entry.ke[c]));
    }
  }
}

int line_named_in(const std::string& message) {
  std::smatch match;
  static const std::regex line_number("line:? ([0-9]+)");
  return std::regex_search(message, match, line_number) ? std::stoi(match[1]) : 0;
}

std::string trimmed(std::string text) {
  text.erase(text.find_last_not_of(" \t\r\n.") + 1);
  return text;
}

}  // namespace

Scene load_obj(const std::filesystem::path& path) {
  Scene scene;
  scene.path = path.string();
  const std::string obj_text = read_file(path, scene.path, 0);
  const ObjIndex index = index_obj(obj_text, path.stem().string(), scene);

  // The MTL files are read here, relative to the OBJ, and handed to tinyobjloader as one text: it
  // then never searches paths of its own, and every material is known to every `usemtl`.
  std::vector<MtlEntry> entries;
  std::string mtl_text;
  // Every fallback to the default material warns; the first is kept, as the likely why should nothing emit.
  int defaulted_line = 0;
  std::string defaulted_why;
  const auto warn_of_default = [&](int line, const std::string& why, const std::string& consequence) {
    if (defaulted_why.empty()) {
      defaulted_line = line;
      defaulted_why = why;
    }
    scene.warnings.push_back(located(scene.path, line, why + ": " + consequence));
  };
  for (const NamedLine& library : index.mtllib) {
    const std::filesystem::path mtl_path = library_path(path, library.name);
    std::error_code error;
    if (!std::filesystem::is_regular_file(mtl_path, error)) {
      warn_of_default(library.line, fmt::format("material library '{}' was not found", library.name),
                      "its materials are replaced by the default material");
      continue;
    }
    const std::string text = read_file(mtl_path, mtl_path.string(), 0);
    index_mtl(text, mtl_path.string(), entries, scene.warnings);
    mtl_text += text + "\n";
  }
  for (const MtlEntry& entry : entries) check_material(entry);

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(obj_text, mtl_text, config)) {
    throw InputError(scene.path, line_named_in(reader.Error()), trimmed(reader.Error()));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  std::size_t face_total = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) face_total += shape.mesh.num_face_vertices.size();
  if (face_total != index.faces.size() || attrib.vertices.size() != 3 * scene.positions.size()) {
    throw InputError(scene.path, 0, "the faces and vertices read do not match the file's `f` and `v` lines");
  }

  std::map<std::string, const MtlEntry*> entry_of_name;  // the first definition wins, as in tinyobjloader
  for (const MtlEntry& entry : entries) entry_of_name.emplace(entry.name, &entry);
  std::map<int, int> scene_material_of;  // tinyobjloader material index (-1: none) -> Scene material
  std::vector<bool> usemtl_warned(index.usemtl.size(), false);
  const auto material_for = [&](int tiny_material, const FaceLine& face) {
    const MtlEntry* entry = nullptr;
    if (tiny_material >= 0) {
      const auto found = entry_of_name.find(reader.GetMaterials()[tiny_material].name);
      if (found != entry_of_name.end() && !found->first.empty()) entry = found->second;
    }
    const bool known = entry != nullptr;
    if (!known && face.usemtl >= 0 && !usemtl_warned[face.usemtl]) {
      usemtl_warned[face.usemtl] = true;
      const NamedLine& use = index.usemtl[face.usemtl];
      warn_of_default(use.line, fmt::format("material '{}' is not defined in any material library read so far", use.name),
                      "the default material is used");
    }
    const int key = known ? tiny_material : -1;
    const auto found = scene_material_of.find(key);
    if (found != scene_material_of.end()) return found->second;
    Material material;
    if (known) {
      material.name = entry->name;
      material.reflectance = entry->kd;
      material.emission = entry->ke;
      material.line = entry->line;
    } else {
      material.name = "default";
    }
    return scene_material_of[key] = scene.add_material(material);
  };

  std::size_t face_number = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    std::size_t offset = 0;
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face_number) {
      const FaceLine& face = index.faces[face_number];
      const std::vector<std::string_view> words =
          split_words(std::string_view(obj_text).substr(face.text_begin, face.text_size));
      const std::size_t count = shape.mesh.num_face_vertices[f];
      std::vector<Vec3> corners;
      std::vector<int> vertex_ids;
      std::vector<Vec2> uvs;
      for (std::size_t j = 0; j < count; ++j) {
        const tinyobj::index_t& corner = shape.mesh.indices[offset + j];
        const std::string_view reference = j + 1 < words.size() ? words[j + 1] : std::string_view();
        if (corner.vertex_index < 0 || corner.vertex_index >= static_cast<int>(scene.positions.size())) {
          throw InputError(scene.path, face.line,
                           fmt::format("vertex reference '{}' is out of range: the file defines {} vertices",
                                       reference, scene.positions.size()));
        }
        if (corner.texcoord_index >= static_cast<int>(attrib.texcoords.size() / 2) ||
            corner.texcoord_index < -1) {
          throw InputError(
              scene.path, face.line,
              fmt::format("texture coordinate reference '{}' is out of range: the file defines {} "
                          "texture coordinates",
                          reference, attrib.texcoords.size() / 2));
        }
        corners.push_back(scene.positions[corner.vertex_index]);
        vertex_ids.push_back(corner.vertex_index);
        if (corner.texcoord_index >= 0) {
          uvs.emplace_back(attrib.texcoords[2 * corner.texcoord_index],
                           attrib.texcoords[2 * corner.texcoord_index + 1]);
        }
      }
      offset += count;
      if (uvs.size() != corners.size()) uvs.clear();
      scene.add_polygon(corners, material_for(shape.mesh.material_ids[f], face), face.object, face.line,
                        vertex_ids, uvs);
    }
  }

  scene.update_bounds();
  if (scene.patches.empty()) throw NothingToBake(scene.path, 0, "no surface with area: nothing to bake");
  if (!scene.has_emitter() && !defaulted_why.empty())
    throw NothingToBake(scene.path, defaulted_line,
                        fmt::format("no emitter (no material with Ke > 0): nothing to bake; {}, so faces "
                                    "have the default material, which emits nothing",
                                    defaulted_why));
  if (!scene.has_emitter())
    throw NothingToBake(scene.path, 0, "no emitter (no material with Ke > 0): nothing to bake");
  return scene;
}

std::vector<std::filesystem::path> material_libraries(const std::filesystem::path& obj) {
  std::vector<std::filesystem::path> libraries;
  for_each_line(read_file(obj, obj.string(), 0), [&](int, std::size_t, std::string_view content) {
    const std::vector<std::string_view> words = split_words(content);
    if (words.empty() || words[0] != "mtllib") return;
    for (std::size_t i = 1; i < words.size(); ++i) libraries.push_back(library_path(obj, std::string(words[i])));
  });
  return libraries;
}

}  // namespace penumbra
