// report.html and its JSON twin: per image thumbnails, icicle plot, sizes, SSIM and timings.
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <tuple>

#include "spt/errors.hpp"
#include "spt/json_read.hpp"
#include "spt/make.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace spt::make {

namespace {

std::string escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '&': o += "&amp;"; break;
            case '<': o += "&lt;"; break;
            case '>': o += "&gt;"; break;
            case '"': o += "&quot;"; break;
            default: o += c;
        }
    }
    return o;
}

// `path` relative to `dir` (both made absolute first, so that a report outside the output folder
// still finds the outputs).
std::string relative_to(const std::string& path, const fs::path& dir) {
    return fs::absolute(path).lexically_normal().lexically_relative(fs::absolute(dir).lexically_normal()).generic_string();
}

// A relative path as a URL in an attribute: percent-encoded ("a#1.png" is not a fragment), then
// HTML-escaped.
std::string url_attribute(const std::string& relative) {
    std::string url;
    for (const char c : relative) {
        const unsigned char u = static_cast<unsigned char>(c);
        if (std::isalnum(u) || c == '/' || c == '.' || c == '-' || c == '_' || c == '~') {
            url += c;
        } else {
            static const char* hex = "0123456789ABCDEF";
            url += '%';
            url += hex[u >> 4];
            url += hex[u & 15];
        }
    }
    return escape(url);
}

std::string human_bytes(double b) {
    char t[32];
    if (b < 1024) std::snprintf(t, sizeof t, "%.0f B", b);
    else if (b < 1024 * 1024) std::snprintf(t, sizeof t, "%.1f kB", b / 1024);
    else std::snprintf(t, sizeof t, "%.2f MB", b / (1024 * 1024));
    return t;
}

}  // namespace

std::string base64_decode(const std::string& text) {
    auto value = [](char c) -> int {
        if (c >= 'A' && c <= 'Z') return c - 'A';
        if (c >= 'a' && c <= 'z') return c - 'a' + 26;
        if (c >= '0' && c <= '9') return c - '0' + 52;
        if (c == '+') return 62;
        if (c == '/') return 63;
        return -1;
    };
    std::string out;
    unsigned acc = 0;
    int bits = 0;
    for (char c : text) {
        if (c == '=') break;
        const int v = value(c);
        if (v < 0) fail(kExitData, "bad base64 data");
        acc = (acc << 6) | unsigned(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out += char((acc >> bits) & 0xff);
        }
    }
    return out;
}

void check_output_paths(const Manifest& m, const Plan& plan) {
    // What the run reads or publishes, by identity: no output may land on an input image (an
    // output folder among the inputs may hold an image named like NAME.rebuilt.png), and the
    // report on neither.
    std::map<std::string, std::string> taken;
    for (const auto& im : plan.images) taken.emplace(file_identity(im.path), "the input image " + im.path);
    for (const auto& s : plan.steps)
        for (const auto& p : s.publish) {
            const auto [at, fresh] = taken.emplace(file_identity(p.path), "the output " + p.path);
            if (!fresh && at->second.rfind("the input image ", 0) == 0)
                fail(kExitUsage, p.path + ": the output would overwrite " + at->second);
        }
    if (m.report.empty()) return;
    const fs::path html = report_path(m), twin = report_json_path(m);
    if (file_identity(html.string()) == file_identity(twin.string()))
        fail(kExitUsage, html.string() + ": a report named .json would be its own JSON twin (name it .html)");
    std::error_code ec;
    for (const fs::path& p : {html, twin})
        if (fs::is_directory(p, ec)) fail(kExitUsage, p.string() + ": the report's path is a folder");
    std::vector<fs::path> written{html, twin};
    for (const auto& im : plan.images)
        for (const char* kind : {"input", "rebuilt"}) written.push_back(report_thumbnail(m, im.name, kind));
    for (const auto& w : written)
        if (const auto it = taken.find(file_identity(w.string())); it != taken.end())
            fail(kExitUsage, w.string() + ": the report would overwrite " + it->second);
}

json write_report(const Manifest& m, const Plan& plan, const RunSummary& summary) {
    const std::string tag = std::to_string(::getpid());
    const fs::path html_path = report_path(m);
    const fs::path dir = html_path.parent_path();
    const fs::path json_path = report_json_path(m);
    std::error_code ec;
    fs::create_directories(dir, ec);
    const fs::path files = report_files_dir(m);

    const auto& res = summary.results;
    auto result = [&](int step) -> const StepResult* { return step < 0 ? nullptr : &res[std::size_t(step)]; };
    auto ok = [&](const StepResult* r) { return r && (r->state == StepResult::Cached || r->state == StepResult::Ran); };

    json images = json::array();
    std::ostringstream rows;
    for (std::size_t i = 0; i < plan.images.size(); ++i) {
        const int enc = plan.encode_of(int(i));
        if (enc < 0) continue;  // another shard's
        const Image& im = plan.images[i];
        json e;
        e["name"] = im.name;
        e["input"] = im.path;
        e["input_bytes"] = im.size;
        std::string status = "ok", error;
        json timings = json::object();
        for (std::size_t s = 0; s < plan.steps.size(); ++s) {
            if (plan.steps[s].image != int(i)) continue;
            const StepResult& r = res[s];
            if (r.state == StepResult::Failed && error.empty()) {
                status = "failed";
                error = r.error;
            } else if (r.state == StepResult::Skipped && status == "ok") {
                status = "skipped";
            }
            if (is_threaded(plan.steps[s].stage) && ok(&r))
                timings[stage_name(plan.steps[s].stage)] = {{"ms", r.ms}, {"threads", r.threads},
                                                            {"cached", r.state == StepResult::Cached}};
        }
        e["status"] = status;
        if (!error.empty()) e["error"] = error;
        const StepResult* container = result(plan.final_container[i]);
        if (ok(container)) {
            e["container_bytes"] = container->size;
            if (im.size) e["ratio"] = std::round(double(container->size) / double(im.size) * 1000) / 1000;
        }
        const StepResult* rb = result(plan.rebuilt[i]);
        if (ok(rb)) e["rebuilt_bytes"] = rb->size;
        if (m.rebuilt && ok(rb)) e["rebuilt"] = relative_to(plan.steps[std::size_t(plan.rebuilt[i])].publish.front().path, dir);
        std::string tin, tout;
        const StepResult* me = result(plan.metrics[i]);
        if (ok(me)) {
            std::ifstream in(me->object);
            try {
                const json j = parse_json(in);
                e["width"] = j.at("width");
                e["height"] = j.at("height");
                e["channels"] = j.at("channels");
                e["ssim"] = j.at("ssim");
                fs::create_directories(files, ec);
                for (const auto& [field, kind, target] :
                     {std::tuple<const char*, const char*, std::string*>{"thumbnail_input", "input", &tin},
                      {"thumbnail_rebuilt", "rebuilt", &tout}}) {
                    const fs::path p = report_thumbnail(m, im.name, kind);
                    const std::string bytes = base64_decode(j.at(field).get<std::string>());
                    std::ifstream old(p, std::ios::binary);
                    const std::string have((std::istreambuf_iterator<char>(old)), std::istreambuf_iterator<char>());
                    if (!old || have != bytes) write_text_atomic(p, bytes, tag);
                    *target = relative_to(p.string(), dir);
                }
            } catch (const Error&) {
                throw;
            } catch (const std::exception&) {
            }
        }
        auto link = [&](int step) -> std::string {
            if (step < 0 || !ok(result(step)) || plan.steps[std::size_t(step)].publish.empty()) return "";
            return relative_to(plan.steps[std::size_t(step)].publish.front().path, dir);
        };
        const std::string ici = link(plan.icicle[i]);
        if (!tin.empty()) e["thumbnail_input"] = tin;
        if (!tout.empty()) e["thumbnail_rebuilt"] = tout;
        if (!ici.empty()) e["icicle"] = ici;
        if (m.containers && ok(container)) e["container"] = relative_to(plan.steps[std::size_t(plan.final_container[i])].publish.front().path, dir);
        e["timings"] = timings;
        images.push_back(e);

        rows << "<tr" << (status != "ok" ? " class=\"bad\"" : "") << "><td><b>" << escape(im.name) << "</b><br><small>"
             << escape(im.path) << "</small>";
        if (e.contains("width"))
            rows << "<br>" << e["width"].get<int>() << "&times;" << e["height"].get<int>() << "&times;" << e["channels"].get<int>();
        if (!error.empty()) rows << "<br><span class=\"err\">" << escape(error) << "</span>";
        rows << "</td>";
        auto img = [&](const std::string& src) {
            rows << "<td>";
            if (!src.empty()) rows << "<a href=\"" << url_attribute(src) << "\"><img src=\"" << url_attribute(src) << "\"></a>";
            rows << "</td>";
        };
        img(tin);
        img(tout);
        img(ici);
        rows << "<td>" << human_bytes(double(im.size)) << "</td><td>";
        if (e.contains("container_bytes")) rows << human_bytes(e["container_bytes"].get<double>());
        rows << "</td><td>";
        if (e.contains("ssim") && !e["ssim"].is_null()) {
            char t[32];
            std::snprintf(t, sizeof t, "%.4f", e["ssim"].get<double>());
            rows << t;
        }
        rows << "</td><td>";
        for (const auto& [stage, t] : timings.items()) {
            char b[96];
            std::snprintf(b, sizeof b, "%s %.0f ms%s%s<br>", stage.c_str(), t["ms"].get<double>(),
                          t["threads"].get<int>() > 1 ? (" &times;" + std::to_string(t["threads"].get<int>())).c_str() : "",
                          t["cached"].get<bool>() ? " (cached)" : "");
            rows << b;
        }
        rows << "</td></tr>\n";
    }
    json report;
    report["generator"] = "splinetree-make";
    if (!m.source.empty()) report["manifest"] = m.source;
    report["images"] = images;
    report["steps"] = {{"ran", summary.ran}, {"cached", summary.cached}, {"failed", summary.failed}, {"skipped", summary.skipped}};
    report["seconds"] = std::round(summary.seconds * 1000) / 1000;

    std::ostringstream html;
    html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>splinetree make report</title>\n<style>\n"
            "body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}td,th{border:1px solid #ccc;"
            "padding:4px 8px;vertical-align:top;text-align:left}img{max-width:160px;max-height:160px;image-rendering:"
            "pixelated}tr.bad{background:#fee}.err{color:#b00}small{color:#666}\n</style></head><body>\n"
            "<h1>splinetree make report</h1>\n<p>"
         << plan.images.size() << " inputs; steps: " << summary.ran << " ran, " << summary.cached << " cached, "
         << summary.failed << " failed, " << summary.skipped << " skipped. JSON: <a href=\""
         << url_attribute(json_path.filename().string()) << "\">" << escape(json_path.filename().string()) << "</a></p>\n"
         << "<table><tr><th>image</th><th>input</th><th>rebuilt</th><th>icicle</th><th>input size</th>"
            "<th>container</th><th>SSIM</th><th>timings</th></tr>\n"
         << rows.str() << "</table>\n</body></html>\n";
    write_text_atomic(json_path, report.dump(2, ' ', false, json::error_handler_t::replace) + "\n", tag);
    write_text_atomic(html_path, html.str(), tag);
    return report;
}

}  // namespace spt::make
