#pragma once
/// \file
/// Parquet for flat tables, written for this project: thrift compact decoding of the metadata, a reader and
/// a writer (PLAIN and dictionary encodings, data pages v1 and v2, UNCOMPRESSED/SNAPPY/GZIP/ZSTD).
#include "dyngraph/forecast/parquet/codec.hpp"
#include "dyngraph/forecast/parquet/metadata.hpp"
#include "dyngraph/forecast/parquet/reader.hpp"
#include "dyngraph/forecast/parquet/rle.hpp"
#include "dyngraph/forecast/parquet/table.hpp"
#include "dyngraph/forecast/parquet/thrift.hpp"
#include "dyngraph/forecast/parquet/writer.hpp"
