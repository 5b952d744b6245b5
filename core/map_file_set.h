// MapFileSet: a map as the bytes of its files — what MapCatalog reads from
// disk, what vigild sends a worker that lacks the map, and what a worker
// keeps in its cache folder — and the one way to turn those bytes into a
// MapBundle. Whichever way the bytes travelled, the same bytes give the same
// bundle and the same content hash, so a trial run on a fetched copy writes
// the same trial-table row as one run on the original files.
//
// The content hash (MapContentSha256) is SHA-256 over, for each file in the
// order scenario (only when the map has one), YAML, image, graph:
//
//     ROLE SP SIZE LF BYTES
//
// where ROLE is "scenario", "yaml", "image" or "graph", SIZE the file's
// length in bytes in decimal, SP a space and LF a newline. The sizes keep the
// boundaries between files in the hash, so bytes cannot move from one file
// to the next unnoticed. File names are not hashed: the scenario names the
// YAML and graph, and the YAML names the image, so the bytes imply them.
// docs/MAPS.md shows the same computation in five lines of Python.
//
// Pure: nothing here reads a file. SHA-256 is OpenSSL's (libcrypto).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/map_bundle.h"
#include "core/status.h"

namespace vigil {

// One file of a map: its bare name ("cumberland.pgm") and its bytes.
struct MapFile {
  std::string name;
  std::string bytes;
};

struct MapFileSet {
  std::string map;                  // the map's name, the file stem it is asked for by
  std::optional<MapFile> scenario;  // NAME.json, when the map has one
  MapFile yaml, image, graph;
};

// A scenario file (NAME.json): the occupancy YAML and patrol graph it uses
// (bare file names) and the emitter sources it names.
struct MapScenario {
  std::string description;
  std::string occupancy;
  std::string graph;
  std::vector<SourceSpec> sources;
};

// Errors name `source` and the JSON pointer (or line:column) of the problem.
Result<MapScenario> ParseMapScenario(std::string_view text, const std::string& source);

// True for names a map may have: [A-Za-z0-9_.-], 1..128 characters, not
// "." or "..". A name can therefore never reach outside a folder.
bool IsValidMapName(const std::string& name);
// True for a bare file name: not empty, no '/', not "." or "..".
bool IsBareFileName(const std::string& name);

// Lowercase hex SHA-256 of `bytes`.
std::string Sha256Hex(std::string_view bytes);
// True for 64 lowercase hex digits: what Sha256Hex returns.
bool IsSha256Hex(std::string_view text);
// The map's content hash (see the file comment).
std::string MapContentSha256(const MapFileSet& files);

// Parses and checks every file, and assembles the bundle (AssembleMapBundle)
// with its content hash. The set must hang together: the scenario names the
// set's YAML and graph, and the YAML's image is the set's image (by file
// name). `where` says where each file came from, for messages and for
// MapBundle::files() (paths on disk; "vigild:office/office.yaml" for a
// fetched copy); an empty field falls back to the file's name.
Result<std::shared_ptr<const MapBundle>> BuildMapBundle(const MapFileSet& files, MapFiles where = {});

}  // namespace vigil
