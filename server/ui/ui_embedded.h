// The files embedded by embed.cmake (server/ui/assets/ and api/examples/*.json), by name.
#pragma once

#include <cstddef>

namespace sandpile::ui_embedded {

struct EmbeddedFile {
  const char* name;  // the file's name, without its folder
  const char* text;
};

extern const EmbeddedFile kAssets[];
extern const std::size_t kAssetsCount;
extern const EmbeddedFile kExamples[];
extern const std::size_t kExamplesCount;

}  // namespace sandpile::ui_embedded
