/* A minimal engine in C that embeds cobble through its C API
 * (crates/cobble-c/include/cobble.h; docs/engine-integration.md, "From C").
 *
 * It owns its Vulkan 1.3 instance, device, queue, 256x256 colour
 * (R8G8B8A8_SRGB) and depth (D32_SFLOAT, reverse-Z) images and command
 * buffer, and its camera: a look-at view and a reverse-Z perspective with an
 * infinite far plane, computed here. cobble borrows the device, loads the
 * scene file given on the command line, and records into the engine's
 * command buffer each frame over what the engine cleared. Between the two
 * frames the engine adds a material (its own height and albedo pixels) and
 * a quad drawn with it (its own vertex and index arrays) to the prepared
 * scene; the second frame is written as a PNG.
 *
 *   host SCENE OUT.png
 *
 * With COBBLE_VALIDATION=1 the engine enables the validation layer with
 * synchronization validation and prints "validation: N errors, M warnings",
 * exiting 1 when there are any. Built and run by tools/c-example.sh.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vulkan/vulkan.h>

#include "cobble.h"

#define SIZE 256u

static unsigned errors, warnings;

static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                 VkDebugUtilsMessageTypeFlagsEXT type,
                                                 const VkDebugUtilsMessengerCallbackDataEXT *data,
                                                 void *user) {
    (void)type;
    (void)user;
    if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
        errors++;
    } else {
        warnings++;
    }
    fprintf(stderr, "host: validation: %s\n", data->pMessage);
    return VK_FALSE;
}

static void die(const char *what, int code) {
    fprintf(stderr, "host: %s (%d)\n", what, code);
    exit(1);
}

#define VK(call)                          \
    do {                                  \
        VkResult r_ = (call);             \
        if (r_ != VK_SUCCESS) die(#call, r_); \
    } while (0)

#define COBBLE(call)                                              \
    do {                                                          \
        CobbleStatus s_ = (call);                                 \
        if (s_ != COBBLE_STATUS_OK) {                             \
            fprintf(stderr, "host: %s: %s\n", #call, cobble_last_error()); \
            exit(1);                                              \
        }                                                         \
    } while (0)

/* The engine's camera (column-major, Vulkan clip: y down, reverse-Z). */
static void look_at(const float eye[3], const float at[3], float m[16]) {
    float f[3] = {at[0] - eye[0], at[1] - eye[1], at[2] - eye[2]};
    float fl = 1.0f / sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; i++) f[i] *= fl;
    /* s = f x up (up = +Y), u = s x f */
    float s[3] = {-f[2], 0.0f, f[0]};
    float sl = 1.0f / sqrtf(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    s[0] *= sl;
    s[2] *= sl;
    float u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
    float r[16] = {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
                   -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]),
                   -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]),
                   f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2], 1};
    memcpy(m, r, sizeof r);
}

static void reverse_z_infinite(float fov_y, float aspect, float near, float m[16]) {
    float g = 1.0f / tanf(0.5f * fov_y);
    float r[16] = {g / aspect, 0, 0, 0, 0, -g, 0, 0, 0, 0, 0, -1, 0, 0, near, 0};
    memcpy(m, r, sizeof r);
}

static uint32_t memory_type(VkPhysicalDevice pd, uint32_t bits, VkMemoryPropertyFlags flags) {
    VkPhysicalDeviceMemoryProperties p;
    vkGetPhysicalDeviceMemoryProperties(pd, &p);
    for (uint32_t i = 0; i < p.memoryTypeCount; i++)
        if ((bits & (1u << i)) && (p.memoryTypes[i].propertyFlags & flags) == flags) return i;
    die("no memory type", 0);
    return 0;
}

static VkImage image(VkDevice d, VkPhysicalDevice pd, VkFormat format, VkImageUsageFlags usage,
                     VkDeviceMemory *memory) {
    VkImageCreateInfo info = {.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO,
                              .imageType = VK_IMAGE_TYPE_2D,
                              .format = format,
                              .extent = {SIZE, SIZE, 1},
                              .mipLevels = 1,
                              .arrayLayers = 1,
                              .samples = VK_SAMPLE_COUNT_1_BIT,
                              .tiling = VK_IMAGE_TILING_OPTIMAL,
                              .usage = usage | VK_IMAGE_USAGE_TRANSFER_SRC_BIT};
    VkImage img;
    VK(vkCreateImage(d, &info, NULL, &img));
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(d, img, &req);
    VkMemoryAllocateInfo alloc = {.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO,
                                  .allocationSize = req.size,
                                  .memoryTypeIndex = memory_type(pd, req.memoryTypeBits,
                                                                 VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)};
    VK(vkAllocateMemory(d, &alloc, NULL, memory));
    VK(vkBindImageMemory(d, img, *memory, 0));
    return img;
}

static VkImageMemoryBarrier2 barrier(VkImage img, VkImageAspectFlags aspect, VkPipelineStageFlags2 src,
                                     VkAccessFlags2 src_access, VkPipelineStageFlags2 dst,
                                     VkAccessFlags2 dst_access, VkImageLayout from, VkImageLayout to) {
    VkImageMemoryBarrier2 b = {.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2,
                               .srcStageMask = src,
                               .srcAccessMask = src_access,
                               .dstStageMask = dst,
                               .dstAccessMask = dst_access,
                               .oldLayout = from,
                               .newLayout = to,
                               .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                               .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                               .image = img,
                               .subresourceRange = {aspect, 0, 1, 0, 1}};
    return b;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: host SCENE OUT.png\n");
        return 2;
    }
    const char *env = getenv("COBBLE_VALIDATION");
    int validation = env && *env && strcmp(env, "0") != 0;

    /* Instance (with validation and synchronization validation). */
    VkApplicationInfo app = {.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO,
                             .pApplicationName = "c-host",
                             .apiVersion = VK_API_VERSION_1_3};
    const char *layers[] = {"VK_LAYER_KHRONOS_validation"};
    const char *instance_exts[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
    VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    VkValidationFeaturesEXT features = {.sType = VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT,
                                        .enabledValidationFeatureCount = 1,
                                        .pEnabledValidationFeatures = enables};
    VkInstanceCreateInfo ici = {.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO, .pApplicationInfo = &app};
    if (validation) {
        ici.pNext = &features;
        ici.enabledLayerCount = 1;
        ici.ppEnabledLayerNames = layers;
        ici.enabledExtensionCount = 1;
        ici.ppEnabledExtensionNames = instance_exts;
    }
    VkInstance instance;
    VK(vkCreateInstance(&ici, NULL, &instance));
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    PFN_vkDestroyDebugUtilsMessengerEXT destroy_messenger = NULL;
    if (validation) {
        PFN_vkCreateDebugUtilsMessengerEXT create = (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
            instance, "vkCreateDebugUtilsMessengerEXT");
        destroy_messenger = (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
            instance, "vkDestroyDebugUtilsMessengerEXT");
        VkDebugUtilsMessengerCreateInfoEXT mi = {
            .sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT,
            .messageSeverity =
                VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT,
            .messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                           VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                           VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT,
            .pfnUserCallback = on_message};
        VK(create(instance, &mi, NULL, &messenger));
    }

    /* The first physical device with a graphics + compute queue. */
    uint32_t n = 8;
    VkPhysicalDevice pds[8];
    VkResult er = vkEnumeratePhysicalDevices(instance, &n, pds);
    if (er != VK_SUCCESS && er != VK_INCOMPLETE) die("vkEnumeratePhysicalDevices", er);
    VkPhysicalDevice pd = VK_NULL_HANDLE;
    uint32_t family = 0;
    for (uint32_t i = 0; i < n && pd == VK_NULL_HANDLE; i++) {
        uint32_t nf = 16;
        VkQueueFamilyProperties fp[16];
        vkGetPhysicalDeviceQueueFamilyProperties(pds[i], &nf, fp);
        for (uint32_t f = 0; f < nf; f++) {
            if ((fp[f].queueFlags & (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) ==
                (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) {
                pd = pds[i];
                family = f;
                break;
            }
        }
    }
    if (pd == VK_NULL_HANDLE) die("no graphics+compute queue", 0);

    /* The device, with what cobble requires. */
    float priority = 1.0f;
    VkDeviceQueueCreateInfo qi = {.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO,
                                  .queueFamilyIndex = family,
                                  .queueCount = 1,
                                  .pQueuePriorities = &priority};
    VkPhysicalDeviceVulkan13Features f13 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES,
                                            .dynamicRendering = VK_TRUE,
                                            .synchronization2 = VK_TRUE,
                                            .shaderDemoteToHelperInvocation = VK_TRUE};
    VkPhysicalDeviceVulkan12Features f12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES,
                                            .pNext = &f13,
                                            .timelineSemaphore = VK_TRUE};
    VkPhysicalDeviceFeatures base = {.samplerAnisotropy = VK_TRUE};
    const char *device_exts[] = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
    VkDeviceCreateInfo dci = {.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO,
                              .pNext = &f12,
                              .queueCreateInfoCount = 1,
                              .pQueueCreateInfos = &qi,
                              .enabledExtensionCount = 1,
                              .ppEnabledExtensionNames = device_exts,
                              .pEnabledFeatures = &base};
    VkDevice device;
    VK(vkCreateDevice(pd, &dci, NULL, &device));
    VkQueue queue;
    vkGetDeviceQueue(device, family, 0, &queue);

    /* Attachments, readback buffer, command buffer, fence. */
    VkDeviceMemory color_mem, depth_mem, readback_mem;
    VkImage color = image(device, pd, VK_FORMAT_R8G8B8A8_SRGB, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT, &color_mem);
    VkImage depth =
        image(device, pd, VK_FORMAT_D32_SFLOAT, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, &depth_mem);
    VkImageViewCreateInfo vi = {.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO,
                                .image = color,
                                .viewType = VK_IMAGE_VIEW_TYPE_2D,
                                .format = VK_FORMAT_R8G8B8A8_SRGB,
                                .subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1}};
    VkImageView color_view, depth_view;
    VK(vkCreateImageView(device, &vi, NULL, &color_view));
    vi.image = depth;
    vi.format = VK_FORMAT_D32_SFLOAT;
    vi.subresourceRange.aspectMask = VK_IMAGE_ASPECT_DEPTH_BIT;
    VK(vkCreateImageView(device, &vi, NULL, &depth_view));
    VkBufferCreateInfo bi = {.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO,
                             .size = SIZE * SIZE * 4,
                             .usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT};
    VkBuffer readback;
    VK(vkCreateBuffer(device, &bi, NULL, &readback));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device, readback, &req);
    VkMemoryAllocateInfo ai = {
        .sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO,
        .allocationSize = req.size,
        .memoryTypeIndex = memory_type(pd, req.memoryTypeBits,
                                       VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)};
    VK(vkAllocateMemory(device, &ai, NULL, &readback_mem));
    VK(vkBindBufferMemory(device, readback, readback_mem, 0));
    VkCommandPoolCreateInfo pi = {.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO,
                                  .flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
                                  .queueFamilyIndex = family};
    VkCommandPool pool;
    VK(vkCreateCommandPool(device, &pi, NULL, &pool));
    VkCommandBufferAllocateInfo cai = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
                                       .commandPool = pool,
                                       .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
                                       .commandBufferCount = 1};
    VkCommandBuffer cmd;
    VK(vkAllocateCommandBuffers(device, &cai, &cmd));
    VkFenceCreateInfo fi = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence;
    VK(vkCreateFence(device, &fi, NULL, &fence));

    /* The engine's pipeline cache: cobble creates its pipelines through it. */
    VkPipelineCacheCreateInfo pci = {.sType = VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    VkPipelineCache pipeline_cache;
    VK(vkCreatePipelineCache(device, &pci, NULL, &pipeline_cache));

    /* cobble on the engine's device, the scene prepared for its targets. */
    CobbleDeviceInfo info = {.instance = instance,
                             .physical_device = pd,
                             .device = device,
                             .queue_family = family,
                             .queue = queue,
                             .debug_utils = (uint32_t)validation,
                             .pipeline_cache = (uint64_t)(uintptr_t)pipeline_cache};
    CobbleContext *ctx = NULL;
    COBBLE(cobble_context_create(&info, &ctx));
    CobbleTargets targets = {.color_format = VK_FORMAT_R8G8B8A8_SRGB,
                             .depth_format = VK_FORMAT_D32_SFLOAT,
                             .reverse_z = 1};
    CobbleScene *scene = NULL;
    uint64_t upload = 0;
    COBBLE(cobble_scene_load(ctx, argv[1], &targets, &scene, &upload));
    VkSemaphore timeline = (VkSemaphore)(uintptr_t)cobble_timeline_semaphore(ctx);

    CobbleFrame frame = {.command_buffer = cmd,
                         .color_image = (uint64_t)(uintptr_t)color,
                         .depth_image = (uint64_t)(uintptr_t)depth,
                         .width = SIZE,
                         .height = SIZE,
                         .load = 1};
    const float eye[3] = {0.0f, 0.9f, 3.2f}, at[3] = {0.0f, 0.0f, -2.0f};
    look_at(eye, at, frame.view);
    reverse_z_infinite(50.0f * 3.14159265f / 180.0f, 1.0f, 0.05f, frame.proj);

    for (uint32_t f = 0; f < 2; f++) {
        if (f == 1) {
            /* The engine's own quad, 0.6 wide, floating in front of the
             * camera. */
            CobbleVertex quad[4] = {{{-0.3f, 0, -0.3f}, {0, 1, 0}, {0, 0}},
                                    {{0.3f, 0, -0.3f}, {0, 1, 0}, {1, 0}},
                                    {{-0.3f, 0, 0.3f}, {0, 1, 0}, {0, 1}},
                                    {{0.3f, 0, 0.3f}, {0, 1, 0}, {1, 1}}};
            uint32_t idx[6] = {0, 2, 1, 1, 2, 3};
            float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.4f, 0.35f, 1.6f, 1};
            /* Its material, from the engine's own pixels: 16 domes. */
            static uint16_t heights[64 * 64];
            static uint8_t albedo[64 * 64 * 4];
            for (int j = 0; j < 64; j++) {
                for (int i = 0; i < 64; i++) {
                    int di = i % 16 - 8, dj = j % 16 - 8;
                    int h = 65535 - (di * di + dj * dj) * 500;
                    heights[j * 64 + i] = (uint16_t)(h < 0 ? 0 : h);
                    uint8_t *a = &albedo[4 * (j * 64 + i)];
                    a[0] = 180;
                    a[1] = (uint8_t)(150 + (i / 16) * 10);
                    a[2] = (uint8_t)(110 + (j / 16) * 10);
                    a[3] = 255;
                }
            }
            CobbleMaterialDesc md = {.name = "host domes",
                                     .width = 64,
                                     .height = 64,
                                     .heights = heights,
                                     .albedo = albedo,
                                     .depth_scale = 0.04f,
                                     .pixel_depth = 1};
            uint32_t material = 0, id = 0;
            uint64_t done = 0;
            COBBLE(cobble_scene_add_material(ctx, scene, &md, &material, &done));
            if (done > upload) upload = done;
            COBBLE(cobble_scene_add_object(ctx, scene, quad, 4, idx, 6, material, model, &id, &done));
            if (done > upload) upload = done;
        }
        frame.slot = f % 2;
        VkCommandBufferBeginInfo begin = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO,
                                          .flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT};
        VK(vkResetCommandBuffer(cmd, 0));
        VK(vkBeginCommandBuffer(cmd, &begin));
        VkImageMemoryBarrier2 to_attach[2] = {
            barrier(color, VK_IMAGE_ASPECT_COLOR_BIT, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, 0,
                    VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                    VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL),
            barrier(depth, VK_IMAGE_ASPECT_DEPTH_BIT, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT, 0,
                    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                    VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL)};
        VkDependencyInfo dep = {.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO,
                                .imageMemoryBarrierCount = 2,
                                .pImageMemoryBarriers = to_attach};
        vkCmdPipelineBarrier2(cmd, &dep);
        /* The engine's part of the frame: clear to its sky (cobble's own
         * background, so the frame can be compared with cobble's) and to
         * the far plane of reverse-Z. */
        VkRenderingAttachmentInfo ca = {.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO,
                                        .imageView = color_view,
                                        .imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                                        .loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR,
                                        .storeOp = VK_ATTACHMENT_STORE_OP_STORE,
                                        .clearValue.color.float32 = {0.36f, 0.5f, 0.72f, 1.0f}};
        VkRenderingAttachmentInfo da = {.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO,
                                        .imageView = depth_view,
                                        .imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                                        .loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR,
                                        .storeOp = VK_ATTACHMENT_STORE_OP_STORE,
                                        .clearValue.depthStencil = {0.0f, 0}};
        VkRenderingInfo ri = {.sType = VK_STRUCTURE_TYPE_RENDERING_INFO,
                              .renderArea = {{0, 0}, {SIZE, SIZE}},
                              .layerCount = 1,
                              .colorAttachmentCount = 1,
                              .pColorAttachments = &ca,
                              .pDepthAttachment = &da};
        vkCmdBeginRendering(cmd, &ri);
        vkCmdEndRendering(cmd);
        COBBLE(cobble_record(ctx, scene, &frame));
        VkImageMemoryBarrier2 to_copy = barrier(
            color, VK_IMAGE_ASPECT_COLOR_BIT, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
            VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
            VK_ACCESS_2_TRANSFER_READ_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
            VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
        dep.imageMemoryBarrierCount = 1;
        dep.pImageMemoryBarriers = &to_copy;
        vkCmdPipelineBarrier2(cmd, &dep);
        VkBufferImageCopy region = {.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1},
                                    .imageExtent = {SIZE, SIZE, 1}};
        vkCmdCopyImageToBuffer(cmd, color, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback, 1, &region);
        VkMemoryBarrier2 host = {.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER_2,
                                 .srcStageMask = VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                                 .srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                 .dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT,
                                 .dstAccessMask = VK_ACCESS_2_HOST_READ_BIT};
        VkDependencyInfo hdep = {.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO,
                                 .memoryBarrierCount = 1,
                                 .pMemoryBarriers = &host};
        vkCmdPipelineBarrier2(cmd, &hdep);
        VK(vkEndCommandBuffer(cmd));
        /* Wait for cobble's uploads on its timeline. */
        VkSemaphoreSubmitInfo wait = {.sType = VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO,
                                      .semaphore = timeline,
                                      .value = upload,
                                      .stageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT};
        VkCommandBufferSubmitInfo cbi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO,
                                         .commandBuffer = cmd};
        VkSubmitInfo2 si = {.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO_2,
                            .waitSemaphoreInfoCount = 1,
                            .pWaitSemaphoreInfos = &wait,
                            .commandBufferInfoCount = 1,
                            .pCommandBufferInfos = &cbi};
        VK(vkQueueSubmit2(queue, 1, &si, fence));
        VK(vkWaitForFences(device, 1, &fence, VK_TRUE, 60000000000ull));
        VK(vkResetFences(device, 1, &fence));
    }
    void *pixels = NULL;
    VK(vkMapMemory(device, readback_mem, 0, SIZE * SIZE * 4, 0, &pixels));
    COBBLE(cobble_write_png(argv[2], pixels, SIZE, SIZE));
    vkUnmapMemory(device, readback_mem);

    /* cobble's objects first, then the engine's. */
    cobble_scene_destroy(scene);
    cobble_context_destroy(ctx);
    VK(vkDeviceWaitIdle(device));
    vkDestroyPipelineCache(device, pipeline_cache, NULL);
    vkDestroyFence(device, fence, NULL);
    vkDestroyCommandPool(device, pool, NULL);
    vkDestroyBuffer(device, readback, NULL);
    vkFreeMemory(device, readback_mem, NULL);
    vkDestroyImageView(device, color_view, NULL);
    vkDestroyImageView(device, depth_view, NULL);
    vkDestroyImage(device, color, NULL);
    vkDestroyImage(device, depth, NULL);
    vkFreeMemory(device, color_mem, NULL);
    vkFreeMemory(device, depth_mem, NULL);
    vkDestroyDevice(device, NULL);
    if (messenger != VK_NULL_HANDLE) destroy_messenger(instance, messenger, NULL);
    vkDestroyInstance(instance, NULL);
    fprintf(stderr, "wrote %s\n", argv[2]);
    if (validation) {
        printf("validation: %u errors, %u warnings\n", errors, warnings);
        if (errors + warnings > 0) return 1;
    }
    return 0;
}
