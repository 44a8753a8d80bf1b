#pragma once

// Host and plugins build with -fvisibility=hidden; the public API of libfdi is marked
// FDI_EXPORT, and so are the two symbols each plugin exports.
#define FDI_EXPORT __attribute__((visibility("default")))
