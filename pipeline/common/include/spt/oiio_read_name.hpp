// The name to hand OpenImageIO's readers for a file. OpenImageIO 2.4 takes "file?key=value" as a
// file name with options and refuses a '?' without '=' ("malformed filename"), whether or not
// the file exists: such a file is read through a link of a plain name (same extension) in a
// private temporary folder, removed again with this object.
#pragma once

#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace spt {

class OiioReadName {
public:
    explicit OiioReadName(const std::string& path) : name_(path) {
        if (path.find('?') == std::string::npos) return;
        std::string dir = (std::filesystem::temp_directory_path() / "splinetree-read-XXXXXX").string();
        if (::mkdtemp(dir.data()) == nullptr) return;  // then OpenImageIO says what it says
        dir_ = dir;
        std::string extension = std::filesystem::path(path).extension().string();
        if (extension.find('?') != std::string::npos) extension.clear();
        const std::string link = dir_ + "/image" + extension;
        std::error_code ec;
        std::filesystem::create_symlink(std::filesystem::absolute(path, ec), link, ec);
        if (!ec) name_ = link;
    }
    ~OiioReadName() {
        if (dir_.empty()) return;
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    OiioReadName(const OiioReadName&) = delete;
    OiioReadName& operator=(const OiioReadName&) = delete;
    const std::string& name() const { return name_; }

private:
    std::string name_, dir_;
};

}  // namespace spt
