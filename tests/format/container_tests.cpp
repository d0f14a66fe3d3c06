#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <zstd.h>

#include "shared_splines.hpp"
#include "spt/container.hpp"
#include "spt/cp_codec.hpp"
#include "spt/json_read.hpp"
#include "spt/errors.hpp"
#include "spt/staged_file.hpp"
#include "test_docs.hpp"

namespace spt {
namespace {

using test::expect_same;

// Throws spt::Error with exit 65 and a message starting with "name: "; returns the message.
std::string expect_data_error(std::span<const std::uint8_t> bytes, const std::string& name = "x.spt") {
    try {
        (void)deserialize(bytes, name);
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitData) << e.what();
        EXPECT_EQ(std::string(e.what()).rfind(name + ": ", 0), 0u) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "deserialize accepted damaged data";
    return {};
}

// Rebuild a container from its chunks, letting `edit` replace/insert chunks.
std::vector<std::uint8_t> chunk_bytes(const std::vector<std::uint8_t>& file, const ChunkInfo& c) {
    const auto begin = file.begin() + static_cast<std::ptrdiff_t>(c.offset);
    return {begin, begin + static_cast<std::ptrdiff_t>(kChunkHeaderSize + c.stored_length + kChunkTrailerSize)};
}

TEST(Container, RoundTripFullDocument) {
    const Document d = test::make_full_document();
    const auto bytes = serialize(d);
    const Document back = deserialize(bytes, "full.spt");
    expect_same(d, back);
}

TEST(Container, RoundTripPackedDocument) {
    const Document d = test::make_packed_document();
    const auto bytes = serialize(d);
    expect_same(d, deserialize(bytes, "packed.spt"));
}

TEST(Container, RoundTripMinimalAndEmpty) {
    expect_same(test::make_minimal_document(), deserialize(serialize(test::make_minimal_document()), "m"));
    Document empty;
    expect_same(empty, deserialize(serialize(empty), "e"));
}

TEST(Container, CanonicalBytes) {
    for (const Document& d : {test::make_full_document(), test::make_packed_document(), test::make_minimal_document()}) {
        const auto a = serialize(d);
        const auto b = serialize(d);
        EXPECT_EQ(a, b);
        // Reading and writing again gives the same bytes.
        EXPECT_EQ(serialize(deserialize(a, "a")), a);
    }
}

TEST(Container, PackedQuantizesToGrid) {
    Document d = test::make_packed_document();
    d.channels[0].splines.x[0] = 1.06f;  // -> 1.0 on a 0.125 grid
    d.channels[0].splines.r[1] = 2.19f;  // -> 2.25
    const Document back = deserialize(serialize(d), "q");
    EXPECT_EQ(back.channels[0].splines.x[0], 1.0f);
    EXPECT_EQ(back.channels[0].splines.r[1], 2.25f);
    EXPECT_EQ(serialize(back), serialize(deserialize(serialize(back), "q")));
}

TEST(Container, ChunkTableAndLayout) {
    const auto bytes = serialize(test::make_full_document());
    const ContainerInfo info = list_chunks(bytes, "full.spt");
    EXPECT_EQ(info.major, 1);
    EXPECT_EQ(info.minor, 1);
    EXPECT_EQ(info.required_features, 0u);
    std::vector<std::string> types;
    for (const auto& c : info.chunks) types.push_back(c.type);
    const std::vector<std::string> expected = {"META", "TREE", "ATTR", "SKEL", "SPLN", "TREE", "ATTR", "SPLN",
                                               "TREE", "ATTR", "SKEL", "EDIT", "END "};
    EXPECT_EQ(types, expected);
    EXPECT_EQ(std::memcmp(bytes.data(), "\x89SPT\r\n\x1a\n", 8), 0);
    EXPECT_EQ(info.chunks.front().offset, kHeaderSize);
    const ChunkInfo& end = info.chunks.back();
    EXPECT_EQ(end.offset + kChunkHeaderSize + kChunkTrailerSize, bytes.size());
    for (const auto& c : info.chunks) EXPECT_TRUE(c.critical && c.known);
}

TEST(Container, EveryBitFlipIsRejected) {
    const auto good = serialize(test::make_minimal_document());
    ASSERT_LT(good.size(), 1000u);
    int rejected = 0;
    for (std::size_t i = 0; i < good.size(); ++i) {
        for (int mask : {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80, 0xff}) {
            auto bad = good;
            bad[i] ^= static_cast<std::uint8_t>(mask);
            SCOPED_TRACE("byte " + std::to_string(i) + " mask " + std::to_string(mask));
            expect_data_error(bad);
            ++rejected;
        }
    }
    EXPECT_EQ(rejected, static_cast<int>(good.size()) * 9);
}

TEST(Container, EveryByteFlipOfFullDocumentIsRejected) {
    const auto good = serialize(test::make_full_document());
    for (std::size_t i = 0; i < good.size(); ++i) {
        auto bad = good;
        bad[i] ^= 0xff;
        SCOPED_TRACE("byte " + std::to_string(i));
        expect_data_error(bad);
    }
}

TEST(Container, EveryTruncationIsRejected) {
    for (const Document& d : {test::make_full_document(), test::make_packed_document()}) {
        const auto good = serialize(d);
        for (std::size_t n = 0; n < good.size(); ++n) {
            SCOPED_TRACE("length " + std::to_string(n));
            expect_data_error(std::span(good.data(), n));
        }
        // Extra bytes after END are refused too.
        auto longer = good;
        longer.push_back(0);
        EXPECT_NE(expect_data_error(longer).find("after the END chunk"), std::string::npos);
    }
}

struct Crafted : ::testing::Test {
    Document doc = test::make_full_document();
    std::vector<std::uint8_t> file = serialize(doc);
    ContainerInfo info = list_chunks(file, "c");

    // Header + chunks, with `extra` inserted before chunk number `at`.
    std::vector<std::uint8_t> with_chunk(std::size_t at, const std::vector<std::uint8_t>& extra,
                                         std::vector<std::uint8_t> header = {}) {
        std::vector<std::uint8_t> out = header.empty() ? std::vector<std::uint8_t>(file.begin(), file.begin() + kHeaderSize) : header;
        for (std::size_t i = 0; i < info.chunks.size(); ++i) {
            if (i == at) out.insert(out.end(), extra.begin(), extra.end());
            const auto c = chunk_bytes(file, info.chunks[i]);
            out.insert(out.end(), c.begin(), c.end());
        }
        return out;
    }
    static std::vector<std::uint8_t> chunk(const char* type, const std::string& payload, std::uint32_t flags = 0) {
        std::vector<std::uint8_t> out;
        const std::vector<std::uint8_t> p(payload.begin(), payload.end());
        append_chunk(out, type, flags, p, p.size());
        return out;
    }
};

TEST_F(Crafted, UnknownAncillaryChunkIsSkipped) {
    const auto bytes = with_chunk(info.chunks.size() - 1, chunk("tEST", "future ancillary data"));
    expect_same(doc, deserialize(bytes, "c"));
    const auto bytes2 = with_chunk(3, chunk("zzzz", "", 0x80));  // unknown flags too
    expect_same(doc, deserialize(bytes2, "c"));
    const auto listed = list_chunks(bytes, "c");
    EXPECT_FALSE(listed.chunks[listed.chunks.size() - 2].critical);
    EXPECT_FALSE(listed.chunks[listed.chunks.size() - 2].known);
}

// A zstd frame header may claim any content size. A claim no frame of that length can reach is
// refused at once, and a possible one that the stream does not deliver costs memory in
// proportion to the input, not the claim (here 2e9 bytes claimed by 70 kB of empty blocks).
TEST_F(Crafted, ZstdFramesClaimingHugeSizesAreRefusedWithoutReserving) {
    for (const std::size_t empty_blocks : {1u, 23000u}) {
        const std::uint64_t claim = 2000000000;
        std::vector<std::uint8_t> frame = {0x28, 0xB5, 0x2F, 0xFD, 0xE0};  // magic; single segment, 8-byte size
        for (int i = 0; i < 8; ++i) frame.push_back(static_cast<std::uint8_t>(claim >> (8 * i)));
        frame.resize(frame.size() + 3 * empty_blocks, 0);  // raw blocks of no bytes, none the last
        std::vector<std::uint8_t> out(file.begin(), file.begin() + kHeaderSize);
        const auto meta = chunk_bytes(file, info.chunks[0]);
        out.insert(out.end(), meta.begin(), meta.end());
        append_chunk(out, "TREE", 1, frame, claim);
        append_chunk(out, "END ", 0, {}, 0);
        const auto msg = expect_data_error(out, "c");
        EXPECT_NE(msg.find("c: TREE: zstd payload is damaged"), std::string::npos) << msg;
    }
}

TEST(Container, ImageSizesPastTheTreeStagesLimitAreRefused) {
    for (const auto& [w, h] : {std::pair<std::uint32_t, std::uint32_t>{100000, 100000}, {3000000000u, 0}, {0, 300000000}}) {
        Document d = test::make_minimal_document();
        d.width = w;
        d.height = h;
        for (auto& ch : d.channels) {
            ch.pixel_node.clear();
            for (auto* v : {&ch.tree.x0, &ch.tree.y0, &ch.tree.x1, &ch.tree.y1}) std::fill(v->begin(), v->end(), 0u);
        }
        d.lossless = false;
        const auto msg = expect_data_error(serialize(d), "c");
        EXPECT_NE(msg.find("exceeds 2^28 pixels"), std::string::npos) << msg;
    }
}

TEST(Container, MetaMembersTheToolsUseMustHaveTheirShape) {
    // meta.input.float_range was indexed unchecked by the image writer (a crash for []), and a
    // non-object meta.stages failed every stage after its work with a raw library message.
    const std::vector<std::pair<std::string, nlohmann::json>> bad = {
        {"input", {{"float_range", nlohmann::json::array()}}},
        {"input", {{"float_range", {0.5}}}},
        {"input", {{"float_range", "ab"}}},
        {"input", {{"float_range", {1.0, 0.0}}}},
        {"input", 5},
        {"stages", 5}};
    for (const auto& [key, value] : bad) {
        Document d = test::make_minimal_document();
        d.meta[key] = value;
        const auto msg = expect_data_error(serialize(d), "c");
        EXPECT_NE(msg.find("c: META: meta." + key), std::string::npos) << msg;
    }
    Document d = test::make_minimal_document();
    d.meta["input"] = {{"float_range", {-2.5, 7.0}}};
    EXPECT_EQ(deserialize(serialize(d), "c").meta, d.meta);
}

TEST(Container, ChannelsWithoutARootOrWithControlCharactersAreRefused) {
    // A channel of no nodes crashed edit's pixel selector and paste; a name holding a newline
    // broke one-line messages.
    Document d = test::make_minimal_document();
    d.lossless = false;
    for (auto& ch : d.channels) {
        Channel empty;
        empty.name = ch.name;
        ch = std::move(empty);
    }
    // (The reader runs the same tree check as the writer, which refuses to make such a file.)
    try {
        (void)serialize(d);
        ADD_FAILURE() << "serialize wrote a channel without a root";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("a tree without its root node"), std::string::npos) << e.what();
    }
    Document named = test::make_minimal_document();
    named.channels[0].name = "a\nb";
    EXPECT_NE(expect_data_error(serialize(named), "c").find("control characters"), std::string::npos);
}

TEST(Container, DeeplyNestedMetaIsRefused) {
    // nlohmann::json destroys and prints values recursively: a META nested 100,000 deep (200 kB)
    // crashed inspect, edit and pack. The reader takes up to kMaxJsonDepth levels.
    for (const int depth : {kMaxJsonDepth - 8, kMaxJsonDepth + 8}) {
        Document d = test::make_minimal_document();
        nlohmann::json deep = 1;
        for (int i = 0; i < depth; ++i) deep = nlohmann::json::array({std::move(deep)});
        d.meta["deep"] = std::move(deep);  // (META wraps meta in a level or two of its own)
        const auto bytes = serialize(d);
        if (depth < kMaxJsonDepth) {
            EXPECT_EQ(deserialize(bytes, "c").meta, d.meta);
        } else {
            const auto msg = expect_data_error(bytes, "c");
            EXPECT_NE(msg.find("c: META: not valid JSON: nested deeper than"), std::string::npos) << msg;
        }
    }
}

TEST_F(Crafted, UnknownCriticalChunkIsRefused) {
    const auto msg = expect_data_error(with_chunk(2, chunk("TEST", "must understand")), "c");
    EXPECT_NE(msg.find("c: TEST: unknown critical chunk"), std::string::npos) << msg;
}

TEST_F(Crafted, NewerMinorIsRead) {
    const auto bytes = with_chunk(info.chunks.size(), {}, make_header(1, 9, 0));
    expect_same(doc, deserialize(bytes, "c"));
    const auto bytes2 = with_chunk(1, chunk("nEWa", "x"), make_header(1, 3, 0));
    expect_same(doc, deserialize(bytes2, "c"));
}

TEST_F(Crafted, NewerMajorAndUnknownFeaturesAreRefused) {
    auto msg = expect_data_error(with_chunk(info.chunks.size(), {}, make_header(2, 0, 0)), "c");
    EXPECT_NE(msg.find("unsupported format version 2.0"), std::string::npos) << msg;
    msg = expect_data_error(with_chunk(info.chunks.size(), {}, make_header(0, 1, 0)), "c");
    EXPECT_NE(msg.find("unsupported format version"), std::string::npos) << msg;
    msg = expect_data_error(with_chunk(info.chunks.size(), {}, make_header(1, 1, 4)), "c");
    EXPECT_NE(msg.find("unknown features"), std::string::npos) << msg;
}

TEST_F(Crafted, StructuralErrorsWithValidChecksums) {
    // META not first.
    {
        std::vector<std::uint8_t> out(file.begin(), file.begin() + kHeaderSize);
        for (std::size_t i : {1, 0}) {
            const auto c = chunk_bytes(file, info.chunks[i]);
            out.insert(out.end(), c.begin(), c.end());
        }
        for (std::size_t i = 2; i < info.chunks.size(); ++i) {
            const auto c = chunk_bytes(file, info.chunks[i]);
            out.insert(out.end(), c.begin(), c.end());
        }
        EXPECT_NE(expect_data_error(out, "c").find("first chunk must be META"), std::string::npos);
    }
    // Missing END.
    {
        std::vector<std::uint8_t> out(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(info.chunks.back().offset));
        EXPECT_NE(expect_data_error(out, "c").find("missing END"), std::string::npos);
    }
    // A TREE with parent[1] = 1 (not topologically sorted), built by hand.
    {
        Document d = test::make_minimal_document();
        std::vector<std::uint8_t> out = make_header(1, 0, 0);
        const std::string meta = container_meta_json(d).dump();
        append_chunk(out, "META", 0, std::span(reinterpret_cast<const std::uint8_t*>(meta.data()), meta.size()), meta.size());
        std::vector<std::uint8_t> tree;
        auto u32 = [&](std::uint32_t v) { for (int i = 0; i < 4; ++i) tree.push_back(static_cast<std::uint8_t>(v >> (8 * i))); };
        auto u16 = [&](std::uint16_t v) { for (int i = 0; i < 2; ++i) tree.push_back(static_cast<std::uint8_t>(v >> (8 * i))); };
        auto u64 = [&](std::uint64_t v) { for (int i = 0; i < 8; ++i) tree.push_back(static_cast<std::uint8_t>(v >> (8 * i))); };
        // channel 0, 2 nodes, no pixel map; then planar parent, level, area, x0, y0, x1, y1, perimeter, depth
        u32(0); u32(2); tree.push_back(0);
        u32(0); u32(1); u16(1); u16(2); u64(1); u64(1);
        u32(0); u32(0); u32(0); u32(0); u32(1); u32(1); u32(1); u32(1);
        u64(4); u64(4); u32(0); u32(1);
        append_chunk(out, "TREE", 0, tree, tree.size());
        append_chunk(out, "END ", 0, {}, 0);
        const auto msg = expect_data_error(out, "c");
        EXPECT_NE(msg.find("c: TREE: parent[1] = 1 is not < 1"), std::string::npos) << msg;
        // The same with a correct parent is accepted.
        out.resize(kHeaderSize);
        append_chunk(out, "META", 0, std::span(reinterpret_cast<const std::uint8_t*>(meta.data()), meta.size()), meta.size());
        tree[13] = 0;  // parent[1] = 0
        append_chunk(out, "TREE", 0, tree, tree.size());
        append_chunk(out, "END ", 0, {}, 0);
        const Document ok = deserialize(out, "c");
        EXPECT_EQ(ok.channels[0].tree.parent, (std::vector<std::uint32_t>{0, 0}));
        EXPECT_EQ(ok.channels[0].tree.children, (std::vector<std::uint32_t>{1}));
    }
    // A compressed flag on a chunk whose payload is not zstd.
    {
        std::vector<std::uint8_t> out = make_header(1, 0, 0);
        const std::string meta = container_meta_json(Document{}).dump();
        append_chunk(out, "META", 1, std::span(reinterpret_cast<const std::uint8_t*>(meta.data()), meta.size()), 1000);
        append_chunk(out, "END ", 0, {}, 0);
        EXPECT_NE(expect_data_error(out, "c").find("c: META: zstd"), std::string::npos);
    }
}

// What SPEC.md refuses that a checksum does not catch (review of 2026-12-13).
TEST_F(Crafted, SpecViolationsWithValidChecksumsAreRefused) {
    const auto meta = chunk_bytes(file, info.chunks[0]);
    const std::vector<std::uint8_t> header(file.begin(), file.begin() + kHeaderSize);
    // END with a raw length or flags.
    for (const auto& [flags, raw] : {std::pair<std::uint32_t, std::uint64_t>{1, 0}, {0, 5}}) {
        std::vector<std::uint8_t> out(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(info.chunks.back().offset));
        append_chunk(out, "END ", flags, {}, raw);
        const auto msg = expect_data_error(out, "c");
        EXPECT_NE(msg.find("c: END : END chunk"), std::string::npos) << msg;
    }
    // A chunk of two zstd frames (the second empty): SPEC section 1 allows one.
    {
        const auto& t = info.chunks[1];
        ASSERT_EQ(t.type, "TREE");
        ASSERT_EQ(t.flags & 1u, 1u);
        const auto stored = chunk_bytes(file, t);  // 24 header bytes, the frame, 8 checksum bytes
        std::vector<std::uint8_t> two(stored.begin() + 24, stored.begin() + 24 + static_cast<std::ptrdiff_t>(t.stored_length));
        std::vector<std::uint8_t> empty(ZSTD_compressBound(0));
        empty.resize(ZSTD_compress(empty.data(), empty.size(), nullptr, 0, 3));
        two.insert(two.end(), empty.begin(), empty.end());
        std::vector<std::uint8_t> out(header);
        out.insert(out.end(), meta.begin(), meta.end());
        append_chunk(out, "TREE", 1, two, t.raw_length);
        for (std::size_t i = 2; i < info.chunks.size(); ++i) {
            const auto c = chunk_bytes(file, info.chunks[i]);
            out.insert(out.end(), c.begin(), c.end());
        }
        const auto msg = expect_data_error(out, "c");
        EXPECT_NE(msg.find("c: TREE: zstd payload is damaged"), std::string::npos) << msg;
    }
    // "meta" that is not an object.
    {
        nlohmann::json j = container_meta_json(doc);
        j["meta"] = "x";
        const std::string text = j.dump();
        std::vector<std::uint8_t> out(header);
        append_chunk(out, "META", 0, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), text.size());
        for (std::size_t i = 1; i < info.chunks.size(); ++i) {
            const auto c = chunk_bytes(file, info.chunks[i]);
            out.insert(out.end(), c.begin(), c.end());
        }
        const auto msg = expect_data_error(out, "c");
        EXPECT_NE(msg.find("c: META: \"meta\" is not an object"), std::string::npos) << msg;
    }
}

TEST(Files, EndlessStreamsThatAreNotContainersFailAtOnce) {
    // /dev/zero never ends; its first 8 bytes are not the signature.
    try {
        (void)read_container("/dev/zero");
        ADD_FAILURE() << "read /dev/zero";
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitData);
        EXPECT_EQ(std::string(e.what()), "/dev/zero: header: bad signature (not a .spt file, or damaged in transfer)");
    }
}

TEST(Container, SerializeRejectsInconsistentDocuments) {
    Document d = test::make_full_document();
    d.channels[0].tree.parent[3] = 4;
    EXPECT_THROW((void)serialize(d), Error);
    d = test::make_full_document();
    d.channels[1].splines.spline_cp_offset.back() = 99;
    EXPECT_THROW((void)serialize(d), Error);
    d = test::make_full_document();
    d.channels[0].pixel_node.pop_back();
    EXPECT_THROW((void)serialize(d), Error);
    d = test::make_full_document();
    d.channels[0].skeletons.x[0] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW((void)serialize(d), Error);
}

TEST(Files, FilesCommittedTogetherRollBack) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("spt_commit_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    auto put = [](const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; };
    auto get = [](const fs::path& p) {
        std::ifstream in(p, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    auto bytes = [](const std::string& t) { return std::vector<std::uint8_t>(t.begin(), t.end()); };
    const fs::path a = dir / "a.spt", b = dir / "b.png", c = dir / "c.png";
    put(a, "old a");
    put(b, "old b");
    // The second rename fails (its temporary is gone) after the first replaced a.spt: a.spt comes
    // back, b.png is untouched, and no temporary or backup is left.
    StagedFile first = stage_file(a.string(), bytes("new a"));
    StagedFile second = stage_file(b.string(), bytes("new b"));
    fs::remove(second.temp);
    EXPECT_THROW(commit_together({first, second}), Error);
    EXPECT_EQ(get(a), "old a");
    EXPECT_EQ(get(b), "old b");
    // A new file in the same job is removed again.
    first = stage_file(c.string(), bytes("new c"));
    second = stage_file(b.string(), bytes("new b"));
    fs::remove(second.temp);
    EXPECT_THROW(commit_together({first, second}), Error);
    EXPECT_FALSE(fs::exists(c));
    // Both renames succeed.
    commit_together({stage_file(a.string(), bytes("new a")), stage_file(b.string(), bytes("new b"))});
    EXPECT_EQ(get(a), "new a");
    EXPECT_EQ(get(b), "new b");
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"a.spt", "b.png"}));
    fs::remove_all(dir);
}

TEST(Files, AtomicWriteReadAndErrors) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("spt_format_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "out.spt").string();
    const Document d = test::make_full_document();
    write_container(d, path);
    expect_same(d, read_container(path));
    // No temporary left behind.
    int files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
    EXPECT_EQ(files, 1);
    try {
        (void)read_container((dir / "missing.spt").string());
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitNoInput);
    }
    try {
        write_container(d, (dir / "no" / "such" / "dir.spt").string());
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_EQ(e.exit_code, kExitCantCreate);
    }
    // A damaged file names itself in the message.
    {
        std::ofstream(dir / "bad.spt") << "not a container";
        try {
            (void)read_container((dir / "bad.spt").string());
            ADD_FAILURE();
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code, kExitData);
            EXPECT_NE(std::string(e.what()).find("bad.spt: header:"), std::string::npos);
        }
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace spt

namespace spt {
namespace {

// A camera-sized lossless document (512x512, ~34k nodes, pixel map, 60k splines): round trip,
// sizes and timings.
TEST(Container, LargeDocumentRoundTripAndThroughput) {
    Document d;
    d.width = d.height = 512;
    d.color_model = "gray";
    d.lossless = true;
    Channel ch;
    ch.name = "gray";
    const std::uint32_t n = 34092;
    std::mt19937 gen(42);
    auto rng = [&] { return static_cast<std::uint32_t>(gen()); };
    NodeArrays& t = ch.tree;
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t p = i == 0 ? 0 : (i < 16 ? i - 1 : static_cast<std::uint32_t>(rng() % i));
        t.parent.push_back(p);
        t.level.push_back(static_cast<std::uint16_t>(i == 0 ? 0 : std::min(255u, t.level[p] + 1u + rng() % 3)));
        t.area.push_back(1 + rng() % 5000);
        const std::uint32_t x0 = rng() % 500, y0 = rng() % 500;
        t.x0.push_back(i ? x0 : 0);
        t.y0.push_back(i ? y0 : 0);
        t.x1.push_back(i ? x0 + 1 + rng() % 12 : 512);
        t.y1.push_back(i ? y0 + 1 + rng() % 12 : 512);
        t.perimeter.push_back(4 + rng() % 400);
        t.depth.push_back(i == 0 ? 0 : t.depth[p] + 1);
    }
    build_children(t);
    ch.pixel_node.resize(512 * 512);
    for (std::size_t p = 0; p < ch.pixel_node.size(); ++p) ch.pixel_node[p] = static_cast<std::uint32_t>((p / 7 + (p / 512) * 3) % n);
    ch.has_splines = true;
    Splines& s = ch.splines;
    s.node_spline_offset.push_back(0);
    s.spline_cp_offset.push_back(0);
    for (std::uint32_t i = 0; i < n; ++i) {
        const int k = static_cast<int>(rng() % 4);
        for (int b = 0; b < k; ++b) {
            const int m = 4 + static_cast<int>(rng() % 5);
            float x = static_cast<float>(rng() % 4096) / 8, y = static_cast<float>(rng() % 4096) / 8;
            for (int c = 0; c < m; ++c) {
                x += static_cast<float>(static_cast<int>(rng() % 33) - 16) / 8;
                y += static_cast<float>(static_cast<int>(rng() % 33) - 16) / 8;
                s.x.push_back(x);
                s.y.push_back(y);
                s.r.push_back(static_cast<float>(1 + rng() % 160) / 8);
            }
            s.degree.push_back(3);
            s.spline_cp_offset.push_back(static_cast<std::uint32_t>(s.x.size()));
        }
        s.node_spline_offset.push_back(static_cast<std::uint32_t>(s.degree.size()));
    }
    d.channels.push_back(std::move(ch));
    for (bool packed : {false, true}) {
        d.packed = packed;
        const auto t0 = std::chrono::steady_clock::now();
        const auto bytes = serialize(d);
        const auto t1 = std::chrono::steady_clock::now();
        const Document back = deserialize(bytes, "large");
        const auto t2 = std::chrono::steady_clock::now();
        test::expect_same(d, back);
        const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
        std::printf("[large] packed=%d: %zu nodes, %zu splines, %zu control points -> %zu bytes; serialize %.1f ms, deserialize %.1f ms\n",
                    packed, back.channels[0].tree.size(), back.channels[0].splines.degree.size(), back.channels[0].splines.x.size(), bytes.size(), ms(t0, t1), ms(t1, t2));
        for (const auto& c : list_chunks(bytes, "large").chunks)
            std::printf("[large]   %s stored %llu raw %llu\n", c.type.c_str(), static_cast<unsigned long long>(c.stored_length),
                        static_cast<unsigned long long>(c.raw_length));
    }
}

}  // namespace
}  // namespace spt

// ---------------------------------------------------------------- shared splines (format 1.1)

namespace spt {
namespace {

std::vector<std::int32_t> on_grid(const Splines& s, double step) {
    std::vector<std::int32_t> q;
    for (std::size_t i = 0; i < s.x.size(); ++i)
        for (const float v : {s.x[i], s.y[i], s.r[i]}) q.push_back(static_cast<std::int32_t>(std::lround(v / step)));
    return q;
}

TEST(SharedSplines, EveryCopyOfAParentSplineIsFound) {
    const Document d = test::make_shared_document();
    const Splines& s = d.channels[0].splines;
    const std::vector<std::uint32_t> expected(std::begin(test::kSharedSources), std::end(test::kSharedSources));
    EXPECT_EQ(detail::shared_spline_sources(d.channels[0].tree.parent, s, on_grid(s, d.quant_step)), expected);
}

TEST(SharedSplines, PackedFilesStoreCopiesOnceAndReadThemBack) {
    const Document d = test::make_shared_document();
    const auto bytes = serialize(d);
    expect_same(d, deserialize(bytes, "s"));
    const ContainerInfo info = list_chunks(bytes, "s");
    EXPECT_EQ(info.minor, 1);
    EXPECT_EQ(info.required_features, 1u);
    // Work files keep form 0 and need no feature.
    Document work = d;
    work.packed = false;
    const auto work_bytes = serialize(work);
    EXPECT_EQ(list_chunks(work_bytes, "w").required_features, 0u);
    expect_same(work, deserialize(work_bytes, "w"));
    // On camera-like data a third or more of the splines are copies; here the file shrinks too.
    Document distinct = d;
    Splines& s = distinct.channels[0].splines;
    for (std::size_t i = 0; i < s.x.size(); ++i) s.x[i] += static_cast<float>(i) * 0.125f;
    EXPECT_LT(serialize(d).size(), serialize(distinct).size());
}

// The form-2 SPLN payload of make_shared_document, field by field (SPEC.md 5.5), for crafting.
struct FormTwo {
    std::uint32_t splines = 0, cps = 0;
    std::vector<std::uint32_t> node_offset, source, count;
    std::vector<std::uint8_t> degree;
    std::vector<std::int32_t> stored;
    std::vector<std::uint8_t> source_bytes;  // the varints of `source`, unless replaced

    explicit FormTwo(const Document& d) {
        const Splines& s = d.channels[0].splines;
        splines = static_cast<std::uint32_t>(s.degree.size());
        cps = static_cast<std::uint32_t>(s.x.size());
        node_offset = s.node_spline_offset;
        source.assign(std::begin(test::kSharedSources), std::end(test::kSharedSources));
        const std::vector<std::int32_t> q = on_grid(s, d.quant_step);
        for (std::size_t i = 0; i < splines; ++i) {
            if (source[i] != 0) continue;
            degree.push_back(s.degree[i]);
            count.push_back(s.spline_cp_offset[i + 1] - s.spline_cp_offset[i]);
            stored.insert(stored.end(), q.begin() + 3 * s.spline_cp_offset[i], q.begin() + 3 * s.spline_cp_offset[i + 1]);
        }
    }
    static void varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
        for (; v >= 0x80; v >>= 7) out.push_back(static_cast<std::uint8_t>(v | 0x80));
        out.push_back(static_cast<std::uint8_t>(v));
    }
    template <class T>
    static void put(std::vector<std::uint8_t>& out, T v) {
        for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
    }
    std::vector<std::uint8_t> payload() const {
        std::vector<std::uint8_t> out;
        put<std::uint32_t>(out, 0);  // channel
        put<std::uint32_t>(out, static_cast<std::uint32_t>(node_offset.size() - 1));
        put(out, splines);
        put(out, cps);
        put<std::uint8_t>(out, 2);
        for (const std::uint32_t v : node_offset) put(out, v);
        if (source_bytes.empty())
            for (const std::uint32_t v : source) varint(out, v);
        else
            out.insert(out.end(), source_bytes.begin(), source_bytes.end());
        out.insert(out.end(), degree.begin(), degree.end());
        for (const std::uint32_t v : count) varint(out, v);
        const std::vector<std::uint8_t> coded = encode_cp_delta_zstd(stored);
        put<std::uint8_t>(out, 0);  // delta+zstd
        put<std::uint64_t>(out, coded.size());
        out.insert(out.end(), coded.begin(), coded.end());
        return out;
    }
};

struct CraftedShared : ::testing::Test {
    Document doc = test::make_shared_document();
    std::vector<std::uint8_t> file = serialize(doc);
    ContainerInfo info = list_chunks(file, "s");

    // The file with its SPLN chunk replaced by `spln` (stored raw, or zstd-compressed) and the
    // header's features.
    std::vector<std::uint8_t> with_spln(const FormTwo& spln, std::uint64_t features = 1, bool compress = false) const {
        std::vector<std::uint8_t> out = make_header(1, 1, features);
        for (const ChunkInfo& c : info.chunks) {
            if (c.type == "SPLN") {
                const std::vector<std::uint8_t> p = spln.payload();
                if (compress) {
                    std::vector<std::uint8_t> z(ZSTD_compressBound(p.size()));
                    z.resize(ZSTD_compress(z.data(), z.size(), p.data(), p.size(), 19));
                    append_chunk(out, "SPLN", 1, z, p.size());
                } else {
                    append_chunk(out, "SPLN", 0, p, p.size());
                }
            } else {
                const auto b = chunk_bytes(file, c);
                out.insert(out.end(), b.begin(), b.end());
            }
        }
        return out;
    }
};

TEST_F(CraftedShared, TheSpecifiedLayoutReads) { expect_same(doc, deserialize(with_spln(FormTwo(doc)), "s")); }

// A million references to one long spline: 1.2 GB of control points from a chunk of a few
// hundred bytes. Refused before anything that size is allocated.
TEST_F(CraftedShared, ExpansionByReferencesIsRefused) {
    FormTwo f(doc);
    const std::uint32_t refs = 1000000, m = 100;
    f.splines = 1 + refs;
    f.cps = m * (1 + refs);
    f.node_offset = {0, 1, 1 + refs, 1 + refs, 1 + refs, 1 + refs};
    f.source.assign(1 + refs, 1);
    f.source[0] = 0;
    f.degree = {1};
    f.count = {m};
    f.stored.assign(3 * m, 0);
    const auto bytes = with_spln(f, 1, true);
    EXPECT_LT(bytes.size(), 2000u);
    const auto msg = expect_data_error(bytes, "s");
    EXPECT_NE(msg.find("s: SPLN: control-point count 100000100 is implausible for a chunk of"), std::string::npos) << msg;
    // The same expansion with references 1000 times fewer is within the bound and reads.
    FormTwo small(doc);
    small.splines = 1 + 1000;
    small.cps = m * 1001;
    small.node_offset = {0, 1, 1001, 1001, 1001, 1001};
    small.source.assign(1001, 1);
    small.source[0] = 0;
    small.degree = {1};
    small.count = {m};
    small.stored.assign(3 * m, 0);
    const Document read = deserialize(with_spln(small, 1, true), "s");
    EXPECT_EQ(read.channels[0].splines.x.size(), std::size_t{m} * 1001);
}

TEST_F(CraftedShared, BadReferencesAndCountsAreRefused) {
    struct Case {
        std::function<void(FormTwo&)> damage;
        std::string message;
    };
    const std::vector<Case> cases = {
        {[](FormTwo& f) { f.source[0] = 1; }, "s: SPLN: spline 0 of the root refers to a parent spline"},
        {[](FormTwo& f) { f.source[5] = 3; }, "s: SPLN: spline 5 refers to spline 2 of node 0, which has 2"},
        {[](FormTwo& f) { ++f.cps; }, "s: SPLN: the splines hold 30 control points, the chunk says 31"},
        {[](FormTwo& f) {
             f.source_bytes = {0x80, 0x80, 0x80, 0x80, 0x80, 0x00};
             f.source.erase(f.source.begin());
         },
         "s: SPLN: spline reference: varint longer than 5 bytes"},
        {[](FormTwo& f) {
             f.source_bytes = {0xff, 0xff, 0xff, 0xff, 0x7f};
             f.source.erase(f.source.begin());
         },
         "s: SPLN: spline reference: varint exceeds 32 bits"},
        // The last count is then read from the coder byte (0).
        {[](FormTwo& f) { f.count.pop_back(); }, "s: SPLN: the splines hold 28 control points, the chunk says 30"},
        {[](FormTwo& f) { f.node_offset[2] = 1; }, "s: SPLN: node_spline_offset: decreases at 2"},
    };
    for (const Case& c : cases) {
        FormTwo f(doc);
        c.damage(f);
        const auto msg = expect_data_error(with_spln(f), "s");
        EXPECT_NE(msg.find(c.message), std::string::npos) << msg;
    }
    const auto msg = expect_data_error(with_spln(FormTwo(doc), 0), "s");
    EXPECT_NE(msg.find("s: SPLN: control-point form 2 in a file without required feature bit 0"), std::string::npos) << msg;
}

}  // namespace
}  // namespace spt
