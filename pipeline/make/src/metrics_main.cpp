// splinetree-make-metrics IMAGE REBUILT -o OUT.json: the image step of `splinetree make` (SSIM of
// the rebuild and both thumbnails, as one JSON), apart from the driver so that the driver does not
// load OpenImageIO. '-o -' prints the JSON.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "spt/cli.hpp"
#include "spt/make.hpp"

int main(int argc, char** argv) {
    std::string image, rebuilt, output;
    int size = 160;
    return spt::run_tool(
        argc, argv, "make-metrics",
        "SSIM (Gaussian 11x11, sigma 1.5) of REBUILT against IMAGE and thumbnails of both, as JSON",
        [&](CLI::App& app, spt::CommonOptions&) {
            app.add_option("image", image, "Input image")->required();
            app.add_option("rebuilt", rebuilt, "Rebuilt image")->required();
            app.add_option("-o,--output", output, "Output JSON ('-' = stdout)")->required();
            app.add_option("--thumbnail-size", size, "Longest side of the thumbnails (px)")
                ->check(spt::kPositive)->capture_default_str();
        },
        [&](const spt::CommonOptions&) {
            namespace fs = std::filesystem;
            const fs::path scratch = output == "-" ? fs::temp_directory_path() : fs::absolute(output).parent_path();
            const std::string text = spt::make::image_metrics(image, rebuilt, size, scratch.string()).dump() + "\n";
            if (output == "-") {
                std::cout << text;
                return;
            }
            const std::string tmp = output + ".tmp";
            {
                std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
                if (!out) spt::fail(spt::kExitCantCreate, output + ": cannot create");
                out << text;
                if (!out.flush()) spt::fail(spt::kExitIo, output + ": write failed");
            }
            if (std::rename(tmp.c_str(), output.c_str()) != 0) spt::fail(spt::kExitCantCreate, output + ": cannot rename into place");
        });
}
