// Every truth a headline figure is scored against shares no code with the approximation it
// scores: this lists the renderer's shading functions (every BODHI_FN and BODHI_CONST of
// renderer/gpu/ShadingMath.h, the G-buffer's material and relief-mapping functions of
// renderer/passes/gbuffer_surface.glsl, the CPU twins of its sky integrals in
// renderer/scene/Environment.h and renderer/EnvBrdf.h) and fails if the truth's code (the path
// tracer, the per-term reference, the glTF BRDF, the displaced height fields, and every accuracy/
// header they include) names one. Allowed by name are the definitions both sides must share for the
// images to be comparable at all, each with its reason below; none of them approximates light
// transport.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::string kRoot = BODHI_SOURCE_DIR;

std::string readFile(const std::string& relative) {
    std::ifstream in(kRoot + "/" + relative);
    EXPECT_TRUE(in.good()) << relative;
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Source text without comments and string literals (a comment may name what it does not call).
std::string codeOnly(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
        if (s.compare(i, 2, "//") == 0) {
            while (i < s.size() && s[i] != '\n') ++i;
        } else if (s.compare(i, 2, "/*") == 0) {
            const std::size_t e = s.find("*/", i + 2);
            i = e == std::string::npos ? s.size() : e + 2;
        } else if (s[i] == '"') {
            ++i;
            while (i < s.size() && s[i] != '"') i += s[i] == '\\' ? 2 : 1;
            ++i;
            out += "\"\"";
        } else {
            out += s[i++];
        }
    }
    return out;
}

// The renderer's approximations, by name.
std::set<std::string> rendererShadingNames() {
    std::set<std::string> names;
    const std::string shading = codeOnly(readFile("renderer/gpu/ShadingMath.h"));
    const std::regex fn(R"(BODHI_FN\s+[\w:]+\s+(\w+)\s*\()"),
        constant(R"(BODHI_CONST\(\s*\w+\s*,\s*(\w+))");
    for (const auto& re : {fn, constant})
        for (std::sregex_iterator it(shading.begin(), shading.end(), re), end; it != end; ++it)
            names.insert((*it)[1]);
    // The G-buffer's material functions (relief mapping among them), GLSL only.
    const std::string surface = codeOnly(readFile("renderer/passes/gbuffer_surface.glsl"));
    const std::regex glslFn(R"((?:^|\n)\s*(?:vec[234]|float|bool|mat3|void)\s+(\w+)\s*\()");
    for (std::sregex_iterator it(surface.begin(), surface.end(), glslFn), end; it != end; ++it)
        names.insert((*it)[1]);
    // Functions and types declared at namespace scope in the CPU twins of the sky integrals.
    const std::regex decl(R"((?:^|\n)(?:[\w:<>,\s]+?)\s(\w+)\s*\([^;{]*\)\s*;)"),
        type(R"((?:class|struct)\s+(\w+))");
    for (const char* header : {"renderer/scene/Environment.h", "renderer/EnvBrdf.h"}) {
        const std::string text = codeOnly(readFile(header));
        for (const auto& re : {decl, type})
            for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it)
                names.insert((*it)[1]);
    }
    return names;
}

// Shared definitions, not approximations.
const std::map<std::string, std::string> kAllowed = {
    {"toneMapGrade", "the display transform: truth and frame are compared as displayed"},
    {"acesFilm", "the display transform (inside toneMapGrade)"},
    {"linearToSrgb", "the display transform's sRGB encoding"},
    {"luminance", "Rec. 709 luminance weights (a definition; the truth has its own)"},
    {"pointLightFalloff", "the point lights' emission as the scene defines them"},
    {"kPi", "pi"},
    {"kHalfMax", "the clamp of a sample to fp16's largest value, as the frame stores it"},
    {"LatLong", "the sky image's type"},
    {"dirToLatLongUv", "the sky image's parametrisation"},
    {"latLongUvToDir", "the sky image's parametrisation"},
    {"loadLatLongExr", "reading the sky image"},
    {"constantLatLong", "a uniform sky image (tests)"},
    {"latLongUv", "the sky image's parametrisation"},
};

// The truth's files and every accuracy/ header they include, transitively.
std::vector<std::string> truthFiles() {
    std::vector<std::string> todo = {"accuracy/PathTracer.cpp", "accuracy/Reference.cpp",
                                     "accuracy/GltfBrdf.cpp", "accuracy/Relief.cpp"};
    std::set<std::string> seen;
    const std::regex inc(R"(#include\s+"(accuracy/[\w/]+\.h)\")");
    for (std::size_t i = 0; i < todo.size(); ++i) {
        if (!seen.insert(todo[i]).second) continue;
        const std::string text = readFile(todo[i]);
        for (std::sregex_iterator it(text.begin(), text.end(), inc), end; it != end; ++it)
            todo.push_back((*it)[1]);
    }
    return {seen.begin(), seen.end()};
}

// "file: name" for every forbidden name the code uses.
std::vector<std::string> sharedUses(const std::string& file, const std::string& code,
                                    const std::set<std::string>& names) {
    std::vector<std::string> uses;
    for (const std::string& n : names) {
        if (kAllowed.count(n)) continue;
        if (std::regex_search(code, std::regex("\\b" + n + "\\b"))) uses.push_back(file + ": " + n);
    }
    return uses;
}

TEST(TruthIndependence, TheListOfRendererShadingFunctionsIsComplete) {
    const std::set<std::string> names = rendererShadingNames();
    // The ones whose use would make a truth a copy of its approximation; the list must find
    // them, or the scan below checks nothing.
    for (const char* n : {"cookTorrance",
                          "ggxD",
                          "fresnelSchlick",
                          "smithGgxVisibility",
                          "parallaxRayUv",
                          "kMinParallaxViewZ",
                          "parallaxFade",
                          "kParallaxFadeStart",
                          "reliefUv",
                          "surfaceUv",
                          "ssaoKernelFalloff",
                          "gtaoSliceVisibility",
                          "skyLobeExponent",
                          "shIrradiance",
                          "irradianceMapUv",
                          "decodeSpecular",
                          "kMinRoughness",
                          "kMinShadingNdotV",
                          "IrradianceIntegrator",
                          "IrradianceMap",
                          "projectIrradianceMap",
                          "bruteForceIrradiance",
                          "specularAlbedoByQuadrature",
                          "envBrdf"})
        EXPECT_TRUE(names.count(n)) << n << " not found in the renderer's headers";
    std::string all;
    for (const auto& n : names) all += n + " ";
    RecordProperty("renderer_shading_names", all);
}

TEST(TruthIndependence, TheScanFindsARendererFunctionInTruthCode) {
    const std::set<std::string> names = rendererShadingNames();
    EXPECT_FALSE(sharedUses("x", "f += gpu::cookTorrance(n, v, l, r, f0);", names).empty());
    EXPECT_FALSE(sharedUses("x", "float o = ssaoKernelFalloff(d / r);", names).empty());
    EXPECT_TRUE(sharedUses("x", codeOnly("// cookTorrance in a comment\nint a;"), names).empty());
}

TEST(TruthIndependence, NoTruthCallsTheRenderersShadingFunctions) {
    const std::set<std::string> names = rendererShadingNames();
    const std::vector<std::string> files = truthFiles();
    EXPECT_GE(files.size(), 7u);  // the four sources and at least their own headers
    std::vector<std::string> uses;
    for (const std::string& f : files)
        for (auto& u : sharedUses(f, codeOnly(readFile(f)), names)) uses.push_back(u);
    std::string list;
    for (const auto& u : uses) list += "\n  " + u;
    EXPECT_TRUE(uses.empty()) << "truth code uses the renderer's approximations:" << list;
}

}  // namespace
