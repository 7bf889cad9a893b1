#include "server/FrameMeta.h"

#include <cstdio>

#include "protocol/PassTimes.h"

namespace bodhi::server {

namespace {

std::string ms(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return buf;
}

}  // namespace

void FrameMeta::setFrame(const core::FrameImage& image) {
    frameId = image.frameId;
    gpuMs = image.gpuTotalMs;
    readbackMs = image.readbackMs;
    renderCpuMs = image.cpuMs;
    latencyMs = image.latencyMs;
    passTimes = protocol::passTimesHeader(image);
}

void FrameMeta::setRequest(const core::FrameDesc& desc,
                           const core::AutoQualityTable& table) {
    stage = desc.stages.empty() ? core::Stage::Final : desc.stages.front();
    qualityMode = desc.autoQuality ? "auto" : "request";
    qualitySettings = core::describeQuality(desc);
    if (!desc.autoQuality) return;
    qualityNote = table.fallbackNote(desc.scene);
    // Which of the table's sizes chose the knobs (the desc was admitted, so there is one).
    if (const auto* entry = table.entryFor(desc.scene, desc.width, desc.height))
        qualityMeasured = core::measuredSize(*entry);
}

std::vector<std::pair<std::string, std::string>> restHeaders(const FrameMeta& m) {
    std::vector<std::pair<std::string, std::string>> h;
    h.emplace_back("X-Bodhi-Gpu-Ms", m.passTimes);
    for (const auto& t : kSharedTimings) h.emplace_back(std::string(t.header), ms(m.*t.meta));
    h.emplace_back("X-Bodhi-Frame-Latency-Ms", ms(m.latencyMs));
    h.emplace_back("X-Bodhi-Predicted-Ms", ms(m.predictedMs));
    h.emplace_back("X-Bodhi-Encoder", std::string(core::encoderName(m.encoder)));
    h.emplace_back("X-Bodhi-Frame-Id", std::to_string(m.frameId));
    h.emplace_back("X-Bodhi-Stage", std::string(core::stageName(m.stage)));
    h.emplace_back("X-Bodhi-Quality", m.qualityMode);
    h.emplace_back("X-Bodhi-Quality-Settings", m.qualitySettings);
    if (!m.qualityNote.empty()) h.emplace_back("X-Bodhi-Quality-Note", m.qualityNote);
    if (!m.qualityMeasured.empty())
        h.emplace_back("X-Bodhi-Quality-Measured-Size", m.qualityMeasured);
    return h;
}

protocol::FrameHeader frameHeader(const FrameMeta& m) {
    protocol::FrameHeader h;
    h.frameId = m.frameId;
    h.stage = m.stage;
    for (const auto& t : kSharedTimings) h.*t.field = static_cast<float>(m.*t.meta);
    h.inputSeq = m.inputSeq;
    h.format = m.format;
    h.stageCount = m.stageCount;
    h.width = m.width;
    h.height = m.height;
    h.serverTimeUs = m.serverTimeUs;
    h.flags = (m.key ? protocol::kFrameKey : 0u) | (m.video ? protocol::kFrameVideo : 0u);
    h.bitrateKbps = m.bitrateKbps;
    return h;
}

}  // namespace bodhi::server
