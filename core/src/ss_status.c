#include "starsieve.h"

const char *ss_status_message(int status)
{
    switch (status) {
    case SS_OK: return "ok";
    case SS_ELEVEL: return "level is outside 1..16";
    case SS_EDOMAIN: return "an angle or count is outside its range (or NaN)";
    case SS_ECELL: return "cell id or code is outside the mesh";
    case SS_ETRUNC: return "output buffer too small";
    case SS_ENULL: return "a required pointer is NULL";
    case SS_EUNSORTED: return "index arrays are inconsistent";
    case SS_EIMG_TRUNC: return "image truncated: the buffer is shorter than the image";
    case SS_EIMG_MAGIC: return "not a starsieve catalog image (wrong magic)";
    case SS_EIMG_VERSION: return "image format version not supported";
    case SS_EIMG_BYTEORDER: return "image byte-order mark is not little-endian";
    case SS_EIMG_CRC: return "image CRC-32 mismatch: the image is corrupt";
    case SS_EIMG_LAYOUT: return "image layout inconsistent (sizes, level, cell count, or a table not where the layout puts it)";
    case SS_EIMG_SIZE: return "image table extends beyond the image or into the next table";
    case SS_EIMG_ORDER: return "image tables or cell offsets out of order";
    case SS_EIMG_RECORD: return "image star record is not a unit vector in its cell";
    case SS_EIMG_HEADER: return "image header field out of range (sensor, epoch, reserved bytes or source name)";
    case SS_EIMG_TRAILING: return "bytes after the image's CRC: the buffer is longer than the image";
    case SS_EIMG_PAIRS: return "a pair of the pair section outside the stars or its range, out of order, or in the wrong k-vector bin";
    case SS_EIMG_CAPS: return "a cell-cap list of the image past its stars, not ascending, or not every record its cell's cones can see; or its offsets out of order";
    case SS_EIMG_STARS: return "image stars the writer would not write: fewer than 4, an id of 0 or past 2^63 - 1, a magnitude outside [-2, 30], or a cell out of (magnitude, id) order";
    case SS_EIMG_PATTERNS: return "the flight image's pattern table is refused: a key, record or run out of its range, or a count that is not its own";
    default: return "unknown status";
    }
}
