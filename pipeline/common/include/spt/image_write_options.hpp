// How an image file stores the samples it is given, beyond their geometry and depth (shared by
// image_io.hpp and the OpenImageIO module).
#pragma once

namespace spt {

struct ImageWriteOptions {
    // EXR samples are written as half floats: level / max, or with from_float mapped back
    // through [float_lo, float_hi] (the range the reader quantized a float input by).
    double float_lo = 0.0, float_hi = 1.0;
    bool from_float = false;
    // The last channel is straight alpha (marked as alpha; EXR colour gets premultiplied by it);
    // otherwise the channels are written as they are (--raw-channels).
    bool last_is_alpha = false;
    // EXIF/TIFF orientation 1..8, stored where the format has the tag (the pixels stay as given).
    int orientation = 1;
};

}  // namespace spt
