// The security tests' main: every participant of this binary talks through the transports, as
// separate processes would. Fast DDS otherwise hands samples between participants of one
// process directly, past the transports and so past the capture and the crypto plugin.
#include <gtest/gtest.h>

#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

int main(int argc, char** argv) {
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(
      settings);  // 2.9: no factory setter yet
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
