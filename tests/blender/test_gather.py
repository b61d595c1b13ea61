"""The gatherer's image rule: an 8-bit image file reaches the native core as its bytes exactly
where those bytes are what Blender holds (every format in materials.BYTE_EXACT_FORMATS, checked
against Image.pixels here), and as Blender's float pixels everywhere else; a render is the same
to the bit either way."""

import os
import random
import unittest
from array import array

import bpy

import helpers
from strata import gather
from strata.pure import materials

SIZE = 24


def blender_floats(image):
    width, height = image.size
    pixels = array("f", [0.0]) * (width * height * 4)
    image.pixels.foreach_get(pixels)
    return pixels


def saved_image(folder, name, file_format, color_mode, depth="8", extension=None):
    """An image of varied colours and alphas saved by Blender in ``file_format`` and loaded back."""
    width, height = 37, 23  # odd sizes: no row padding hides a stride mistake
    source = bpy.data.images.new(f"{name} source", width, height, alpha=True)
    rng = random.Random(name)
    source.pixels.foreach_set(array("f", [rng.randrange(256) / 255.0 for _ in range(width * height * 4)]))
    scene = bpy.context.scene
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode = file_format, color_mode
    if depth and "color_depth" in settings.bl_rna.properties and file_format in {"PNG", "TIFF"}:
        settings.color_depth = depth
    path = os.path.join(folder, f"{name}.{extension or file_format.lower()}")
    source.save_render(path, scene=scene)
    bpy.data.images.remove(source)
    return bpy.data.images.load(path, check_existing=False)


class ImageBytesTest(unittest.TestCase):
    def setUp(self):
        helpers.reset_scene()
        self.folder = helpers.temp_dir("gather")
        gather.store.clear()

    def assertBytesAreBlendersPixels(self, image):
        read = gather.native_pixels(image)
        pixels, width, height = read
        self.assertIsInstance(pixels, bytearray, f"{image.name}: read as Blender's float pixels")
        self.assertEqual((width, height), tuple(image.size))
        floats = blender_floats(image)
        self.assertEqual(len(pixels), len(floats))
        # Image.pixels is byte * (1.0f / 255.0f) in float32 (an exact product in a double, then
        # rounded to float32 by the array)
        inverse = array("f", [1.0 / 255.0])[0]
        from_bytes = array("f", (b * inverse for b in pixels))
        mismatches = [i for i in range(len(floats)) if from_bytes[i] != floats[i]]
        self.assertEqual(mismatches[:8], [], f"{image.name}: {len(mismatches)} values differ from Image.pixels")

    def test_every_byte_exact_format_reads_as_the_bytes_blender_holds(self):
        cases = [("png rgba", "PNG", "RGBA"), ("png rgb", "PNG", "RGB"), ("png grey", "PNG", "BW"),
                 ("targa", "TARGA", "RGBA"), ("bmp", "BMP", "RGB"), ("jpeg", "JPEG", "RGB"),
                 ("tiff", "TIFF", "RGBA")]
        self.assertEqual({c[1] for c in cases}, set(materials.BYTE_EXACT_FORMATS), "a listed format is not checked")
        for name, file_format, mode in cases:
            with self.subTest(name):
                image = saved_image(self.folder, name, file_format, mode, extension={"TARGA": "tga", "JPEG": "jpg",
                                                                                     "TIFF": "tif"}.get(file_format))
                self.assertEqual(image.file_format, file_format)
                self.assertBytesAreBlendersPixels(image)

    def test_images_blender_changes_or_holds_as_floats_are_read_from_blender(self):
        png = saved_image(self.folder, "straight", "PNG", "RGBA")
        deep = saved_image(self.folder, "deep", "PNG", "RGBA", depth="16")
        self.assertTrue(deep.is_float)
        premultiplied = saved_image(self.folder, "premultiplied", "PNG", "RGBA")
        premultiplied.alpha_mode = "PREMUL"
        generated = bpy.data.images.new("Generated", 8, 8)
        edited = saved_image(self.folder, "edited", "PNG", "RGBA")
        edited.pixels[0] = 0.5  # unsaved paint: Blender's pixels are not the file's any more
        packed = saved_image(self.folder, "packed", "PNG", "RGBA")
        packed.pack()
        self.assertIsInstance(gather.native_pixels(png)[0], bytearray)
        for image in (deep, premultiplied, generated, edited, packed):
            with self.subTest(image.name):
                pixels, width, height = gather.native_pixels(image)
                self.assertIsInstance(pixels, array, f"{image.name} was read from its file")
                self.assertEqual(pixels, blender_floats(image))
        # the GPU view always takes Blender's float pixels (GPU textures are made from floats)
        self.assertIsInstance(gather.native_pixels(png, floats=True)[0], array)

    def test_a_textured_render_is_the_same_to_the_bit_from_bytes_and_from_blenders_pixels(self):
        scene = bpy.context.scene
        bpy.ops.mesh.primitive_plane_add(size=2.0)
        plane = bpy.context.active_object
        plane.strata.is_layer, plane.strata.layer_index = True, 0
        image = saved_image(self.folder, "texture", "PNG", "RGBA")
        plane.data.materials.append(helpers.image_material("Textured", image))
        helpers.top_camera(scene, 2.0)
        scene.strata.shading = "PBR"

        def render():
            gather.store.clear()
            self.assertEqual(bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE), {"FINISHED"})
            return blender_floats(bpy.data.images["Strata Layer View"])

        from_bytes = render()
        self.assertIsInstance(gather.native_pixels(image)[0], bytearray)
        read_file_bytes = gather._read_file_bytes
        gather._read_file_bytes = lambda path: None  # as if no file were byte-exact
        try:
            from_floats = render()
        finally:
            gather._read_file_bytes = read_file_bytes
        self.assertEqual(from_bytes, from_floats)
        spread = max(from_bytes[0::4]) - min(from_bytes[0::4])
        self.assertGreater(spread, 0.3, "the texture was not sampled")


if __name__ == "__main__":
    unittest.main()
