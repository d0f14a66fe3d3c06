// splinetree-inspect FILE [--json] [--node ID | --nodes LIST] [--channel C]
#include <iostream>

#include "spt/cli.hpp"
#include "spt/container.hpp"
#include "spt/inspect.hpp"
#include "spt/node_list.hpp"

int main(int argc, char** argv) {
    std::string file;
    bool json = false;
    std::int64_t node = -1;
    std::string node_list;
    CLI::Option* nodes_option = nullptr;
    std::string channel;
    bool raw_meta = false;
    return spt::run_tool(
        argc, argv, "inspect", "Print the header, chunks, channels and node attributes of a .spt container",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("file", file, "Container to inspect (- = stdin)")->required();
            app.add_flag("--json", json, "Print JSON: the summary follows schemas/inspect.schema.json; with --node, that node's object");
            auto* one = app.add_option("--node", node, "Print this node's attributes, branches and splines")->check(spt::kNonNegative);
            nodes_option = app.add_option("--nodes", node_list, "The same for several nodes, e.g. 1,5,10-20 (with --json: one object per line)")
                                ->excludes(one);
            app.add_flag("--meta", raw_meta, "Print the META chunk's JSON object (schemas/meta.schema.json)");
            app.add_option("--channel", channel, "Channel name or index for --node and --nodes (default: the first)");
        },
        [&](const spt::CommonOptions&) {
            const std::vector<std::uint8_t> bytes = spt::read_container_bytes(file);
            const std::string name = spt::shown_path(file);
            const spt::ContainerInfo info = spt::list_chunks(bytes, name);
            const spt::Document doc = spt::deserialize(bytes, name);
            if (raw_meta) {
                std::cout << spt::json_line(spt::container_meta_json(doc), json ? 2 : -1) << "\n";
                return;
            }
            spt::refuse_empty_node_list(*nodes_option, name);
            if (node >= 0 || nodes_option->count() > 0) {
                if (doc.channels.empty()) spt::fail(spt::kExitUsage, name + ": the container has no channels");
                spt::naming_file(name, [&] {
                    const std::size_t c = channel.empty() ? 0 : spt::resolve_channel(doc, channel);
                    if (node >= 0) {
                        if (json) std::cout << spt::json_line(spt::inspect_node(doc, c, static_cast<std::uint64_t>(node)), 2) << "\n";
                        else std::cout << spt::inspect_node_text(doc, c, static_cast<std::uint64_t>(node));
                        return;
                    }
                    for (const std::uint32_t n : spt::parse_node_list(node_list, doc.channels[c].tree.size())) {
                        if (json) std::cout << spt::json_line(spt::inspect_node(doc, c, n)) << "\n";
                        else std::cout << spt::inspect_node_text(doc, c, n);
                    }
                });
                return;
            }
            if (!channel.empty()) spt::naming_file(name, [&] { return spt::resolve_channel(doc, channel); });  // validate the name
            if (json) std::cout << spt::json_line(spt::inspect_summary(doc, info), 2) << "\n";
            else std::cout << spt::inspect_summary_text(doc, info);
        });
}
