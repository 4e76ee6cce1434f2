#include "can_options.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <string_view>

#include "mqrbf/canopen/cob_id.hpp"

namespace mqrbf::cli {
namespace {

bool parse_node(std::string_view text, std::uint32_t& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return !text.empty() && ec == std::errc{} && ptr == end && canopen::is_node_id(out);
}

}  // namespace

planner::Result<std::vector<std::uint8_t>> parse_nodes(const std::string& text, const std::string& flag) {
  const planner::Error bad{flag + ": '" + text + "' is not a node list (e.g. 1-6 or 1,2,5; node-ids 1-127)"};
  std::vector<std::uint8_t> nodes;
  std::string_view rest = text;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    std::uint32_t first = 0;
    std::uint32_t last = 0;
    if (const std::size_t dash = item.find('-'); dash != std::string_view::npos) {
      if (!parse_node(item.substr(0, dash), first) || !parse_node(item.substr(dash + 1), last) || last < first) {
        return bad;
      }
    } else if (!parse_node(item, first)) {
      return bad;
    } else {
      last = first;
    }
    for (std::uint32_t node = first; node <= last; ++node) {
      if (std::find(nodes.begin(), nodes.end(), node) != nodes.end()) {
        return planner::Error{flag + ": node " + std::to_string(node) + " is listed twice"};
      }
      nodes.push_back(static_cast<std::uint8_t>(node));
    }
  }
  if (nodes.empty()) {
    return bad;
  }
  return nodes;
}

}  // namespace mqrbf::cli
