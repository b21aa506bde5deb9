#include "data/sequence_io.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/h5.h"

namespace refold::data {
namespace {

void CheckSizes(const Sequence& s) {
  size_t f = static_cast<size_t>(s.frames());
  auto bad = [&](const char* name, size_t got, size_t want) {
    if (got != want) {
      throw InputError(std::string("sequence: ") + name + " has " + std::to_string(got) +
                       " values, expected " + std::to_string(want) + " for " +
                       std::to_string(f) + " frames");
    }
  };
  if (s.grasped.size() % 2 != 0) bad("grasped", s.grasped.size(), f * 2);
  bad("positions", s.positions.size(), f * kVertices * 3);
  bad("hands", s.hands.size(), f * 6);
  bad("motions", s.motions.size(), f * 6);
  bad("table", s.table.size(), f * 2);
}

std::string SeqWhat(const std::string& what, int id) {
  return what + ": sequence " + std::to_string(id);
}

}  // namespace

std::string SequenceGroupName(int id) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "sequences/%06d", id);
  return buf;
}

void WriteSequence(hid_t file, int id, const Sequence& seq, const nlohmann::json& meta,
                   int deflate) {
  CheckSizes(seq);
  h5::Handle g = h5::CreateGroup(file, SequenceGroupName(id));
  hsize_t f = static_cast<hsize_t>(seq.frames());
  hsize_t k = static_cast<hsize_t>(seq.spans.size());
  if (seq.manipulations.size() != k) {
    throw InputError("sequence: " + std::to_string(seq.manipulations.size()) +
                     " manipulations but " + std::to_string(k) + " spans");
  }
  hid_t g_id = g.id();
  h5::WriteDataset(g_id, "positions", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {f, kGrid, kGrid, 3},
                   seq.positions.data(), {1, kGrid, kGrid, 3}, deflate);
  h5::WriteDataset(g_id, "grasped", H5T_STD_I16LE, H5T_NATIVE_INT16, {f, 2}, seq.grasped.data());
  h5::WriteDataset(g_id, "hands", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {f, 2, 3}, seq.hands.data());
  h5::WriteDataset(g_id, "motions", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {f, 2, 3},
                   seq.motions.data());
  h5::WriteDataset(g_id, "table", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {f, 2}, seq.table.data());
  h5::WriteDataset(g_id, "manipulations", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {k, 6},
                   k ? seq.manipulations[0].data() : nullptr);
  h5::WriteDataset(g_id, "spans", H5T_STD_I32LE, H5T_NATIVE_INT32, {k, 2},
                   k ? seq.spans[0].data() : nullptr);
  h5::WriteStringAttr(g_id, "meta", meta.is_null() ? "{}" : meta.dump());
}

Sequence ReadSequence(hid_t file, int id, const std::string& what, bool positions) {
  std::string w = SeqWhat(what, id);
  h5::Handle g = h5::OpenGroup(file, SequenceGroupName(id), w);
  hid_t g_id = g.id();
  std::vector<hsize_t> pd = h5::DatasetDims(g_id, "positions", w);
  if (pd.size() != 4 || pd[1] != kGrid || pd[2] != kGrid || pd[3] != 3) {
    throw InputError(w + ": positions must have shape [F,32,32,3]");
  }
  size_t f = pd[0];
  auto check = [&](const char* name, std::vector<hsize_t> want) {
    if (h5::DatasetDims(g_id, name, w) != want) {
      std::ostringstream s;
      s << w << ": " << name << " must have shape [";
      for (size_t i = 0; i < want.size(); ++i) s << (i ? "," : "") << want[i];
      s << "]";
      throw InputError(s.str());
    }
  };
  check("grasped", {f, 2});
  check("hands", {f, 2, 3});
  check("motions", {f, 2, 3});
  check("table", {f, 2});
  std::vector<hsize_t> md = h5::DatasetDims(g_id, "manipulations", w);
  if (md.size() != 2 || md[1] != 6) throw InputError(w + ": manipulations must have shape [K,6]");
  size_t k = md[0];
  check("spans", {k, 2});
  Sequence s;
  s.grasped.resize(f * 2);
  s.hands.resize(f * 6);
  s.motions.resize(f * 6);
  s.table.resize(f * 2);
  s.manipulations.resize(k);
  s.spans.resize(k);
  h5::ReadDataset(g_id, "grasped", H5T_NATIVE_INT16, f * 2, s.grasped.data(), w);
  h5::ReadDataset(g_id, "hands", H5T_NATIVE_FLOAT, f * 6, s.hands.data(), w);
  h5::ReadDataset(g_id, "motions", H5T_NATIVE_FLOAT, f * 6, s.motions.data(), w);
  h5::ReadDataset(g_id, "table", H5T_NATIVE_FLOAT, f * 2, s.table.data(), w);
  h5::ReadDataset(g_id, "manipulations", H5T_NATIVE_FLOAT, k * 6,
                  k ? s.manipulations[0].data() : nullptr, w);
  h5::ReadDataset(g_id, "spans", H5T_NATIVE_INT32, k * 2, k ? s.spans[0].data() : nullptr, w);
  if (positions) {
    s.positions.resize(f * kVertices * 3);
    h5::ReadDataset(g_id, "positions", H5T_NATIVE_FLOAT, s.positions.size(), s.positions.data(),
                    w);
  }
  return s;
}

void ReadPositions(hid_t file, int id, int first, int count, float* out, const std::string& what) {
  std::string w = SeqWhat(what, id);
  h5::Handle g = h5::OpenGroup(file, SequenceGroupName(id), w);
  if (first < 0 || count < 0) throw InputError(w + ": negative frame range");
  h5::ReadRows(g.id(), "positions", H5T_NATIVE_FLOAT, static_cast<hsize_t>(first),
               static_cast<hsize_t>(count), out, w);
}

std::vector<std::array<int32_t, 2>> ReadSpans(hid_t file, int id, const std::string& what) {
  std::string w = SeqWhat(what, id);
  h5::Handle g = h5::OpenGroup(file, SequenceGroupName(id), w);
  std::vector<hsize_t> d = h5::DatasetDims(g.id(), "spans", w);
  if (d.size() != 2 || d[1] != 2) throw InputError(w + ": spans must have shape [K,2]");
  std::vector<std::array<int32_t, 2>> spans(d[0]);
  h5::ReadDataset(g.id(), "spans", H5T_NATIVE_INT32, d[0] * 2, d[0] ? spans[0].data() : nullptr, w);
  return spans;
}

nlohmann::json ReadSequenceMeta(hid_t file, int id, const std::string& what) {
  std::string w = SeqWhat(what, id);
  h5::Handle g = h5::OpenGroup(file, SequenceGroupName(id), w);
  if (!h5::HasAttr(g.id(), "meta")) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(h5::ReadStringAttr(g.id(), "meta", w));
  } catch (const nlohmann::json::exception&) {
    throw InputError(w + ": attribute meta is not valid JSON");
  }
}

std::vector<int> SequenceIds(hid_t file, const std::string& what) {
  std::vector<int> ids;
  if (!h5::Exists(file, "sequences")) return ids;
  h5::Handle g = h5::OpenGroup(file, "sequences", what);
  for (const std::string& name : h5::ListGroup(g.id())) {
    char* end = nullptr;
    long v = std::strtol(name.c_str(), &end, 10);
    if (name.empty() || *end != '\0' || v < 0) {
      throw InputError(what + ": unexpected group /sequences/" + name);
    }
    ids.push_back(static_cast<int>(v));
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

// A checklist in the order of the header's promise, each check a few lines that add to the
// same list of problems; its length is the list's.
std::vector<std::string> ValidateSequence(const Sequence& s, int settle_frames) {
  std::vector<std::string> problems;
  auto add = [&](const std::string& p) {
    if (problems.size() < 20) problems.push_back(p);
  };
  int f = s.frames();
  size_t uf = static_cast<size_t>(f);
  if (s.positions.size() != uf * kVertices * 3 || s.hands.size() != uf * 6 ||
      s.motions.size() != uf * 6 || s.table.size() != uf * 2) {
    add("array sizes disagree with the frame count " + std::to_string(f));
    return problems;
  }
  if (s.manipulations.size() != s.spans.size()) {
    add("manipulations and spans differ in count");
    return problems;
  }
  for (size_t i = 0; i < s.positions.size(); ++i) {
    if (!std::isfinite(s.positions[i])) {
      add("non-finite position at frame " + std::to_string(i / (kVertices * 3)));
      break;
    }
  }
  for (size_t i = 0; i < s.table.size(); ++i) {
    if (!std::isfinite(s.table[i])) {
      add("non-finite table offset at frame " + std::to_string(i / 2));
      break;
    }
  }
  // spans: contiguous from frame 0, each with its settle frames
  int expected_first = 0;
  for (size_t k = 0; k < s.spans.size(); ++k) {
    auto [a, b] = s.spans[k];
    std::string mk = "manipulation " + std::to_string(k);
    if (a != expected_first) add(mk + " starts at frame " + std::to_string(a) + ", expected " +
                                 std::to_string(expected_first));
    if (b - a < settle_frames + 1 || b >= f) {
      add(mk + " has a bad span [" + std::to_string(a) + ", " + std::to_string(b) + "]");
      return problems;
    }
    expected_first = b;
    const auto& m = s.manipulations[k];
    for (int i = 0; i < 6; ++i) {
      bool may_nan = (i == 2 || i == 3);
      if (!std::isfinite(m[i]) && !(may_nan && std::isnan(m[i]))) add(mk + " has a non-finite value");
    }
    if (std::isnan(m[2]) != std::isnan(m[3])) add(mk + " has half a second grasp point");
    // release and settle frames carry no motion
    int settle_end = k + 1 == s.spans.size() ? b + 1 : b;  // frame b is k+1's first frame
    for (int t = b - settle_frames; t < settle_end; ++t) {
      for (int i = 0; i < 6; ++i) {
        if (s.motions[static_cast<size_t>(t) * 6 + i] != 0.0f) {
          add(mk + ": non-zero motion in settle frame " + std::to_string(t));
          t = settle_end;
          break;
        }
      }
    }
  }
  if (!s.spans.empty() && s.spans.back()[1] != f - 1) {
    add("last manipulation ends at frame " + std::to_string(s.spans.back()[1]) + " of " +
        std::to_string(f));
  }
  for (int t = 0; t < f; ++t) {
    for (int h = 0; h < 2; ++h) {
      int g = s.grasped[static_cast<size_t>(t) * 2 + h];
      const float* hp = &s.hands[(static_cast<size_t>(t) * 2 + h) * 3];
      const float* mp = &s.motions[(static_cast<size_t>(t) * 2 + h) * 3];
      std::string at = "frame " + std::to_string(t) + " hand " + std::to_string(h);
      if (g < -1 || g >= kVertices) add(at + ": grasped vertex " + std::to_string(g) + " out of range");
      bool finite = std::isfinite(hp[0]) && std::isfinite(hp[1]) && std::isfinite(hp[2]);
      bool nan = std::isnan(hp[0]) && std::isnan(hp[1]) && std::isnan(hp[2]);
      if (g >= 0 && !finite) add(at + ": holds a vertex but its position is not finite");
      if (g < 0 && !nan) add(at + ": holds nothing but its position is not NaN");
      bool moving = mp[0] != 0 || mp[1] != 0 || mp[2] != 0;
      if (!std::isfinite(mp[0]) || !std::isfinite(mp[1]) || !std::isfinite(mp[2])) {
        add(at + ": non-finite motion");
      } else if (moving) {
        const float* hn = hp + 6;
        if (g < 0 || t + 1 >= f || !std::isfinite(hn[0]) || !std::isfinite(hn[1]) ||
            !std::isfinite(hn[2])) {
          add(at + ": moves without holding a vertex");
        } else {
          for (int i = 0; i < 3; ++i) {
            if (std::abs(mp[i] - (hn[i] - hp[i])) > 1e-5f) {
              add(at + ": motion differs from hands[f+1] - hands[f]");
              break;
            }
          }
        }
      }
    }
  }
  return problems;
}

void WriteSequenceFile(const std::string& path, const Sequence& seq, const nlohmann::json& attrs) {
  AtomicWrite(path, [&](const std::string& tmp) {
    try {
      h5::Handle f = h5::CreateFile(tmp);
      h5::WriteStringAttr(f.id(), "format", "refold-sequences");
      h5::WriteIntAttr(f.id(), "format_version", kSequenceFormatVersion);
      h5::WriteStringAttr(f.id(), "meta", attrs.is_null() ? "{}" : attrs.dump());
      WriteSequence(f.id(), 0, seq);
      if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0) throw InputError("cannot write " + path);
      f.CloseOrThrow(path);
    } catch (const InputError& e) {
      // HDF5's messages name the dataset; the user needs the file
      const std::string m = e.what();
      throw InputError(m.rfind(path, 0) == 0 ? m : path + ": " + m);
    }
  });
}

Sequence ReadSequenceFile(const std::string& path) {
  h5::Handle f = h5::OpenFile(path);
  std::vector<int> ids = SequenceIds(f.id(), path);
  if (ids.empty()) throw InputError(path + ": holds no sequence");
  return ReadSequence(f.id(), ids.front(), path);
}

nlohmann::json ReadSequenceFileAttrs(const std::string& path) {
  h5::Handle f = h5::OpenFile(path);
  if (!h5::HasAttr(f.id(), "meta")) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(h5::ReadStringAttr(f.id(), "meta", path));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path + ": attribute meta is not valid JSON");
  }
}

}  // namespace refold::data
