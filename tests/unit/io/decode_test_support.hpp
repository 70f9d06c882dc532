#pragma once
// Decoding what the writers wrote, with the formats' own libraries: libwebp's WebPAnimDecoder
// for animated WebP, libavformat/libavcodec for MP4. What a player sees.

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}
#include <webp/demux.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace charanim::test {

struct DecodedWebp {
  bool ok = false;
  int width = 0, height = 0, frames = 0;
  int loop_count = -1;           // 0 = forever
  bool has_alpha = false;        // the VP8X alpha flag
  std::vector<int> timestamps_ms;  // end time of each frame
  std::vector<cv::Mat> bgra;     // composited frames, CV_8UC4 straight alpha
};

inline DecodedWebp decode_webp(const std::filesystem::path& p) {
  DecodedWebp d;
  std::ifstream in(p, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WebPData data{reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()};
  WebPAnimDecoderOptions options;
  if (!WebPAnimDecoderOptionsInit(&options)) return d;
  options.color_mode = MODE_BGRA;
  WebPAnimDecoder* dec = WebPAnimDecoderNew(&data, &options);
  if (!dec) return d;
  WebPAnimInfo info;
  if (!WebPAnimDecoderGetInfo(dec, &info)) {
    WebPAnimDecoderDelete(dec);
    return d;
  }
  d.width = static_cast<int>(info.canvas_width);
  d.height = static_cast<int>(info.canvas_height);
  d.loop_count = static_cast<int>(info.loop_count);
  d.frames = static_cast<int>(info.frame_count);
  const WebPDemuxer* demux = WebPAnimDecoderGetDemuxer(dec);
  d.has_alpha = (WebPDemuxGetI(demux, WEBP_FF_FORMAT_FLAGS) & ALPHA_FLAG) != 0;
  d.ok = true;
  while (WebPAnimDecoderHasMoreFrames(dec)) {
    std::uint8_t* buffer = nullptr;
    int timestamp = 0;
    if (!WebPAnimDecoderGetNext(dec, &buffer, &timestamp)) {
      d.ok = false;
      break;
    }
    d.bgra.push_back(cv::Mat(d.height, d.width, CV_8UC4, buffer).clone());
    d.timestamps_ms.push_back(timestamp);
  }
  WebPAnimDecoderDelete(dec);
  return d;
}

struct DecodedVideo {
  bool ok = false;
  std::string format;        // container, e.g. "mov,mp4,m4a,3gp,3g2,mj2"
  std::string codec;         // "h264"
  std::string pixel_format;  // "yuv420p"
  int width = 0, height = 0;
  double fps = 0;            // the stream's average frame rate
  std::vector<cv::Mat> bgr;  // every decoded frame
};

inline DecodedVideo decode_video(const std::filesystem::path& p) {
  DecodedVideo d;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, p.c_str(), nullptr, nullptr) < 0) return d;
  const AVCodec* codec = nullptr;
  const int s = avformat_find_stream_info(fmt, nullptr) >= 0
                    ? av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0)
                    : -1;
  AVCodecContext* ctx = s >= 0 ? avcodec_alloc_context3(codec) : nullptr;
  if (!ctx || avcodec_parameters_to_context(ctx, fmt->streams[s]->codecpar) < 0 ||
      avcodec_open2(ctx, codec, nullptr) < 0) {
    if (ctx) avcodec_free_context(&ctx);
    avformat_close_input(&fmt);
    return d;
  }
  d.format = fmt->iformat->name;
  d.codec = codec->name;
  d.width = ctx->width;
  d.height = ctx->height;
  d.pixel_format = av_get_pix_fmt_name(ctx->pix_fmt) ? av_get_pix_fmt_name(ctx->pix_fmt) : "";
  d.fps = av_q2d(fmt->streams[s]->avg_frame_rate);
  AVPacket* packet = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  SwsContext* sws = nullptr;
  const auto receive = [&] {
    while (avcodec_receive_frame(ctx, frame) == 0) {
      sws = sws_getCachedContext(sws, frame->width, frame->height,
                                 static_cast<AVPixelFormat>(frame->format), frame->width,
                                 frame->height, AV_PIX_FMT_BGR24, SWS_BILINEAR, nullptr, nullptr,
                                 nullptr);
      // libswscale may write a little past a line's end: give it a padded buffer.
      cv::Mat padded(frame->height + 2, frame->width + 64, CV_8UC3);
      std::uint8_t* dst[1] = {padded.data};
      const int stride[1] = {static_cast<int>(padded.step)};
      sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, stride);
      d.bgr.push_back(padded(cv::Rect(0, 0, frame->width, frame->height)).clone());
    }
  };
  while (av_read_frame(fmt, packet) >= 0) {
    if (packet->stream_index == s) {
      avcodec_send_packet(ctx, packet);
      receive();
    }
    av_packet_unref(packet);
  }
  avcodec_send_packet(ctx, nullptr);
  receive();
  d.ok = true;
  if (sws) sws_freeContext(sws);
  av_frame_free(&frame);
  av_packet_free(&packet);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return d;
}

}  // namespace charanim::test
