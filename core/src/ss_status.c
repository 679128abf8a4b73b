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
    default: return "unknown status";
    }
}
