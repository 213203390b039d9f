// The animated GIF writer on giflib 5.2. Frames are LZW-encoded by giflib into memory and written to a
// temporary sibling with one write per frame, so a long run's animation never sits in memory and a writer
// that is killed leaves whole frames behind; finish() closes the file and renames it into place, which
// makes the animation appear whole or not at all. A writer can start from the complete frames of an earlier
// file (GifContinuation): the bytes are copied and giflib goes on after them.
#include "otfluid/render.hpp"

#include <fcntl.h>
#include <gif_lib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <limits>
#include <system_error>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"

namespace otfluid {

namespace {

// Abandons an open handle (EGifCloseFile also frees it); finish() closes explicitly to see the error.
struct CloseGif {
    void operator()(GifFileType* gif) const {
        int ignored = 0;
        EGifCloseFile(gif, &ignored);
    }
};

struct FreeColourMap {
    void operator()(ColorMapObject* map) const { GifFreeMapObject(map); }
};

std::string gif_error(int code) {
    const char* text = GifErrorString(code);
    return text != nullptr ? text : "giflib error " + std::to_string(code);
}

// Where each complete image of a GIF ends (with the extensions before it), after the header (signature,
// screen descriptor, global colour table). A file cut off in the middle of a block has only the complete
// images before it.
struct GifLayout {
    std::vector<std::uintmax_t> frame_ends;
};

GifLayout scan_gif(const std::filesystem::path& file, int max_frames) {
    std::error_code error;
    if (!std::filesystem::is_regular_file(file, error)) throw Error(file.string() + " is not a regular file");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error("cannot read " + file.string());
    std::uintmax_t offset = 0;
    const auto byte = [&]() -> int {
        const int b = in.get();
        if (b != std::char_traits<char>::eof()) ++offset;
        return b;
    };
    const auto skip = [&](std::uintmax_t n) {
        in.ignore(static_cast<std::streamsize>(n));
        offset += static_cast<std::uintmax_t>(in.gcount());
        return static_cast<std::uintmax_t>(in.gcount()) == n;
    };
    // Sub-blocks (a size byte, then that many bytes) up to the empty one; false if the file ends first.
    const auto sub_blocks = [&]() {
        for (;;) {
            const int size = byte();
            if (size < 0) return false;
            if (size == 0) return true;
            if (!skip(static_cast<std::uintmax_t>(size))) return false;
        }
    };
    char signature[6] = {};
    in.read(signature, 6);
    offset += static_cast<std::uintmax_t>(in.gcount());
    if (in.gcount() != 6 || (std::string_view(signature, 6) != "GIF89a" && std::string_view(signature, 6) != "GIF87a"))
        throw Error(file.string() + " is not a GIF file");
    char screen[7] = {};
    in.read(screen, 7);
    offset += static_cast<std::uintmax_t>(in.gcount());
    if (in.gcount() != 7) throw Error(file.string() + " ends inside its header");
    const auto packed = static_cast<unsigned char>(screen[4]);
    if ((packed & 0x80) != 0 && !skip(3u << ((packed & 7) + 1))) throw Error(file.string() + " ends inside its header");
    GifLayout layout;
    while (static_cast<int>(layout.frame_ends.size()) < max_frames) {
        const int introducer = byte();
        if (introducer == 0x21) {
            if (byte() < 0 || !sub_blocks()) break;
        } else if (introducer == 0x2C) {
            if (!skip(8)) break;
            const int image_packed = byte();
            if (image_packed < 0) break;
            if ((image_packed & 0x80) != 0 && !skip(3u << ((image_packed & 7) + 1))) break;
            if (byte() < 0 || !sub_blocks()) break;   // the LZW minimum code size, then the data
            layout.frame_ends.push_back(offset);
        } else {
            break;   // the trailer, the end of the file, or bytes that are not a block
        }
    }
    return layout;
}

// Writes all of `bytes` to the file handle; false (errno set) on failure.
bool write_all(int handle, const GifByteType* bytes, std::size_t size) {
    while (size > 0) {
        const ssize_t written = ::write(handle, bytes, size);
        if (written < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        bytes += written;
        size -= static_cast<std::size_t>(written);
    }
    return true;
}

}  // namespace

struct GifWriter::Impl {
    std::filesystem::path file;
    std::filesystem::path temporary;
    int width = 0;
    int height = 0;
    int delay_centiseconds = 0;
    int handle = -1;
    std::unique_ptr<GifFileType, CloseGif> gif;
    std::vector<GifPixelType> row;   // EGifPutLine masks the line in place, so it gets a copy
    std::vector<GifByteType> pending;   // encoded by giflib, not yet written
    bool finished = false;
    std::string failure;             // why the animation was abandoned; empty while it is fine

    ~Impl() {
        if (handle >= 0) ::close(handle);
    }

    // giflib's output: into memory, written by flush().
    static int output(GifFileType* gif, const GifByteType* bytes, int length) {
        auto& self = *static_cast<Impl*>(gif->UserData);
        self.pending.insert(self.pending.end(), bytes, bytes + length);
        return length;
    }

    // Drops the partial file; the writer is finished afterwards and finish() reports the failure.
    void abandon(const std::string& why) {
        gif.reset();
        if (handle >= 0) ::close(handle);
        handle = -1;
        finished = true;
        failure = why;
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
    }
    [[noreturn]] void fail(const std::string& why) {
        abandon(why);
        throw Error("cannot write " + file.string() + ": " + why);
    }

    void check(int result) {
        if (result != GIF_OK) fail(gif_error(gif->Error));
    }

    void flush() {
        if (!write_all(handle, pending.data(), pending.size())) {
            const int why = errno;
            fail("write to " + temporary.string() + " failed: " + std::strerror(why));
        }
        pending.clear();
    }

    void open(const GifContinuation* continuation) {
        // GIF stores sizes and delays in 16 bits.
        if (width < 1 || height < 1 || width > 65535 || height > 65535)
            throw Error("cannot write " + file.string() + ": image size " + std::to_string(width) + "x" +
                        std::to_string(height) + " is outside [1, 65535]");
        if (delay_centiseconds < 0 || delay_centiseconds > 65535)
            throw Error("cannot write " + file.string() + ": frame delay " + std::to_string(delay_centiseconds) +
                        " cs is outside [0, 65535]");
        row.resize(static_cast<std::size_t>(width));
        // Opened here with 0666, so that the umask decides the permissions as for every other output.
        handle = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
        if (handle < 0) {
            const int why = errno;
            fail("cannot open " + temporary.string() + ": " + std::strerror(why));
        }
        int error = 0;
        gif.reset(EGifOpen(this, output, &error));
        if (!gif) fail("cannot open " + temporary.string() + ": " + gif_error(error));
        write_header();
        if (continuation == nullptr) {
            flush();
            return;
        }
        copy_frames(*continuation);
    }

    // The header a writer of these settings writes must begin the source; then its first frames are copied.
    void copy_frames(const GifContinuation& from) {
        const std::string what = "cannot continue " + file.string() + " from " + from.source.string() + ": ";
        const auto refuse = [&](const std::string& why) {
            abandon(why);
            throw Error(what + why);
        };
        GifLayout layout;
        try {
            layout = scan_gif(from.source, from.frames);
        } catch (const Error& e) {
            refuse(e.what());
        }
        if (static_cast<int>(layout.frame_ends.size()) < from.frames)
            refuse("it has " + std::to_string(layout.frame_ends.size()) + " complete frames, " +
                   std::to_string(from.frames) + " are needed");
        // What this writer wrote so far (header, colour table, loop extension) must begin the source.
        const std::size_t header = pending.size();
        std::ifstream in(from.source, std::ios::binary);
        std::vector<char> source_header(header);
        in.read(source_header.data(), static_cast<std::streamsize>(header));
        const std::uintmax_t end = from.frames > 0 ? layout.frame_ends[static_cast<std::size_t>(from.frames) - 1] : header;
        const auto same = [](const std::vector<char>& a, const std::vector<GifByteType>& b) {
            return a.size() == b.size() &&
                   std::equal(a.begin(), a.end(), b.begin(), [](char x, GifByteType y) { return static_cast<GifByteType>(x) == y; });
        };
        bool matches = in && end >= header && same(source_header, pending);
        // Each kept frame starts with the graphics control block this writer writes (the delay is there).
        const std::vector<GifByteType> control = control_block();
        std::vector<char> frame_start(control.size());
        for (int k = 0; matches && k < from.frames; ++k) {
            in.seekg(static_cast<std::streamoff>(k == 0 ? header : layout.frame_ends[static_cast<std::size_t>(k) - 1]));
            in.read(frame_start.data(), static_cast<std::streamsize>(frame_start.size()));
            matches = in && same(frame_start, control);
        }
        if (!matches) refuse("it was written with another image size, palette or frame delay");
        in.seekg(static_cast<std::streamoff>(header));
        flush();
        std::vector<char> chunk(1 << 20);
        for (std::uintmax_t done = header; done < end;) {
            const auto size = static_cast<std::streamsize>(std::min<std::uintmax_t>(chunk.size(), end - done));
            in.read(chunk.data(), size);
            if (in.gcount() != size) refuse("it could not be read to the end of frame " + std::to_string(from.frames));
            pending.assign(chunk.begin(), chunk.begin() + size);
            flush();
            done += static_cast<std::uintmax_t>(size);
        }
    }

    // The graphics control extension before each frame, as bytes: introducer, label, the block with the
    // delay, terminator.
    std::vector<GifByteType> control_block() const {
        GraphicsControlBlock control{};
        control.DisposalMode = DISPOSAL_UNSPECIFIED;
        control.UserInputFlag = false;
        control.DelayTime = delay_centiseconds;
        control.TransparentColor = NO_TRANSPARENT_COLOR;
        GifByteType extension[4];
        const std::size_t length = EGifGCBToExtension(&control, extension);
        std::vector<GifByteType> block(length + 4, 0);
        block[0] = 0x21;
        block[1] = GRAPHICS_EXT_FUNC_CODE;
        block[2] = static_cast<GifByteType>(length);
        std::copy(extension, extension + length, block.begin() + 3);
        return block;
    }

    void write_header() {
        EGifSetGifVersion(gif.get(), true);
        const auto table = Palette::colours();
        std::array<GifColorType, Palette::size> colours{};
        for (int k = 0; k < Palette::size; ++k) colours[k] = {table[k][0], table[k][1], table[k][2]};
        // giflib copies the map into the screen descriptor.
        const std::unique_ptr<ColorMapObject, FreeColourMap> map(GifMakeMapObject(Palette::size, colours.data()));
        if (!map) fail("out of memory");
        check(EGifPutScreenDesc(gif.get(), width, height, 8, Palette::air, map.get()));

        // NETSCAPE2.0 application extension: sub-block 1 with loop count 0, i.e. loop forever.
        static constexpr char application[] = "NETSCAPE2.0";
        static constexpr GifByteType loop_forever[3] = {1, 0, 0};
        check(EGifPutExtensionLeader(gif.get(), APPLICATION_EXT_FUNC_CODE));
        check(EGifPutExtensionBlock(gif.get(), 11, application));
        check(EGifPutExtensionBlock(gif.get(), 3, loop_forever));
        check(EGifPutExtensionTrailer(gif.get()));
    }
};

GifWriter::GifWriter(const std::filesystem::path& file, int width, int height, int delay_centiseconds)
    : impl_(std::make_unique<Impl>()) {
    impl_->file = file;
    impl_->temporary = temporary_path_for(file);
    impl_->width = width;
    impl_->height = height;
    impl_->delay_centiseconds = delay_centiseconds;
    impl_->open(nullptr);
}

GifWriter::GifWriter(const std::filesystem::path& file, int width, int height, int delay_centiseconds,
                     const GifContinuation& continuation)
    : impl_(std::make_unique<Impl>()) {
    if (continuation.frames < 0) throw Error("cannot continue " + file.string() + ": a negative frame count");
    impl_->file = file;
    impl_->temporary = temporary_path_for(file);
    impl_->width = width;
    impl_->height = height;
    impl_->delay_centiseconds = delay_centiseconds;
    impl_->open(&continuation);
    frames_ = continuation.frames;
}

GifWriter::~GifWriter() {
    // A destructor cannot report; a run that failed elsewhere still gets the frames written so far.
    try {
        finish();
    } catch (...) {
    }
}

void GifWriter::add_frame(const Image& image) {
    Impl& w = *impl_;
    if (w.finished) throw Error("cannot add a frame to " + w.file.string() + ": the GIF is already finished");
    if (image.width != w.width || image.height != w.height ||
        image.pixels.size() != static_cast<std::size_t>(w.width) * static_cast<std::size_t>(w.height))
        throw Error("cannot add a " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                    " frame to " + w.file.string() + ", which is " + std::to_string(w.width) + "x" +
                    std::to_string(w.height));

    const std::vector<GifByteType> control = w.control_block();
    w.check(EGifPutExtension(w.gif.get(), GRAPHICS_EXT_FUNC_CODE, control[2], control.data() + 3));

    w.check(EGifPutImageDesc(w.gif.get(), 0, 0, w.width, w.height, false, nullptr));
    for (int y = 0; y < w.height; ++y) {
        const auto* source = image.pixels.data() + static_cast<std::size_t>(y) * w.width;
        std::copy(source, source + w.width, w.row.begin());
        w.check(EGifPutLine(w.gif.get(), w.row.data(), w.width));
    }
    w.flush();
    ++frames_;
}

void GifWriter::finish() {
    Impl& w = *impl_;
    if (!w.failure.empty())
        throw Error("cannot write " + w.file.string() + ": " + w.failure + " (the animation was abandoned)");
    if (w.finished) return;
    int error = 0;
    // EGifCloseFile writes the trailer and frees the handle whether or not it succeeds.
    if (EGifCloseFile(w.gif.release(), &error) != GIF_OK) w.fail(gif_error(error));
    w.flush();
    const int handle = w.handle;
    w.handle = -1;
    if (::close(handle) != 0) {
        const int why = errno;
        w.fail("closing " + w.temporary.string() + " failed: " + std::strerror(why));
    }
    w.finished = true;
    std::error_code renamed;
    std::filesystem::rename(w.temporary, w.file, renamed);
    if (renamed) w.fail(renamed.message());
}

int gif_complete_frames(const std::filesystem::path& file) {
    return static_cast<int>(scan_gif(file, std::numeric_limits<int>::max()).frame_ends.size());
}

int gif_delay_centiseconds(double dt, int frame_every) {
    if (!(std::isfinite(dt) && dt > 0.0) || frame_every < 1)
        throw Error("gif delay: dt must be positive and frame_every at least 1");
    const double centiseconds = 100.0 * dt * frame_every;
    return static_cast<int>(std::clamp<long>(std::lround(std::min(centiseconds, 65535.0)), 2, 65535));
}

}  // namespace otfluid
