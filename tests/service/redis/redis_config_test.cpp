#include "service/redis/redis_config.h"

#include <gtest/gtest.h>

namespace sgalign::redis {
namespace {

TEST(ParseRedisUrlTest, ReadsHostPortAndDatabase) {
  auto endpoint = ParseRedisUrl("redis://cache.internal:6380/3");
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  EXPECT_EQ(endpoint->host, "cache.internal");
  EXPECT_EQ(endpoint->port, 6380);
  EXPECT_EQ(endpoint->db, 3);
  EXPECT_TRUE(endpoint->password.empty());
}

TEST(ParseRedisUrlTest, DefaultsPortAndDatabase) {
  auto endpoint = ParseRedisUrl("redis://redis");
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  EXPECT_EQ(endpoint->host, "redis");
  EXPECT_EQ(endpoint->port, 6379);
  EXPECT_EQ(endpoint->db, 0);
}

TEST(ParseRedisUrlTest, ReadsPasswordButNeverPrintsIt) {
  auto endpoint = ParseRedisUrl("redis://:s3cret@10.0.0.5:7000/1");
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  EXPECT_EQ(endpoint->password, "s3cret");
  EXPECT_EQ(endpoint->host, "10.0.0.5");
  EXPECT_EQ(endpoint->ToString(), "10.0.0.5:7000/1");
}

TEST(ParseRedisUrlTest, RejectsTlsWithAClearMessage) {
  auto endpoint = ParseRedisUrl("rediss://redis:6379");
  ASSERT_FALSE(endpoint.ok());
  EXPECT_EQ(endpoint.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(endpoint.status().message().find("TLS"), std::string::npos);
}

TEST(ParseRedisUrlTest, RejectsBadPortsSchemesAndHosts) {
  for (const char* url : {"http://redis:6379", "redis://redis:0", "redis://redis:99999",
                          "redis://redis:port", "redis://:6379", "redis://redis:6379/x"}) {
    auto endpoint = ParseRedisUrl(url);
    EXPECT_FALSE(endpoint.ok()) << url;
    EXPECT_EQ(endpoint.status().code(), StatusCode::kInvalidArgument) << url;
  }
}

}  // namespace
}  // namespace sgalign::redis
