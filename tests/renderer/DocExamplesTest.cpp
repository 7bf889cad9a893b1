// The header examples in protocol/PROTOCOL.md and protocol/openapi.yaml are what the code sends:
// one real frame (llvmpipe, tiny) gives the X-Bodhi-Gpu-Ms pass names, and each documented
// example must list the same names in the same order, formatted name=ms.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "protocol/PassTimes.h"
#include "renderer/Renderer.h"

using namespace bodhi;

namespace {

std::string slurp(const std::string& p) {
    std::ifstream in(p);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::vector<std::string> keys(const std::string& header) {
    std::vector<std::string> out;
    std::stringstream ss(header);
    for (std::string kv; std::getline(ss, kv, ',');) out.push_back(kv.substr(0, kv.find('=')));
    return out;
}

}  // namespace

TEST(DocExamples, GpuMsHeaderExamplesNameTheRealPassesInOrder) {
    render::RendererOptions o;
    o.log = false;
    render::Renderer r(o);
    core::FrameDesc d;  // the REST example: the final stage only, a small size
    d.width = 64;
    d.height = 36;
    const auto frame = r.render(d);
    ASSERT_TRUE(frame.ok()) << frame.error;
    const std::string real = protocol::passTimesHeader(frame);
    EXPECT_TRUE(std::regex_match(real, std::regex(R"([a-z_]+=\d+\.\d{3}(,[a-z_]+=\d+\.\d{3})*)")))
        << real;
    std::vector<std::string> want = keys(real);
    // The GPU JPEG encoder adds its pass where it runs; the examples show the frame without it.
    std::erase(want, "jpeg");
    const std::string src = BODHI_SOURCE_DIR;
    const std::pair<std::string, std::regex> docs[] = {
        {src + "/protocol/PROTOCOL.md", std::regex(R"(# X-Bodhi-Gpu-Ms: (\S+))")},
        {src + "/protocol/openapi.yaml", std::regex(R"(X-Bodhi-Gpu-Ms:.*e\.g\. ([a-z_=0-9.,]+))")},
    };
    for (const auto& [file, pattern] : docs) {
        std::smatch m;
        const std::string text = slurp(file);
        ASSERT_TRUE(std::regex_search(text, m, pattern))
            << file << " has no X-Bodhi-Gpu-Ms example";
        EXPECT_EQ(keys(m[1]), want) << file << ": " << m[1] << "\n   real: " << real;
        EXPECT_TRUE(std::regex_match(std::string(m[1]),
                                     std::regex(R"([a-z_]+=\d+\.\d{3}(,[a-z_]+=\d+\.\d{3})*)")))
            << file << ": " << m[1];
    }
}
